// Little-endian byte writer and bounds-checked reader for the v4d file formats.
//
// The reader never steps past its end: the first failed read or check records a Status (sticky,
// after dav1d's getbits) and every later read returns zero, so a parser can read a whole structure
// and test ok() once. Errors carry the absolute byte offset and the field name.
#ifndef V4D_BYTE_IO_H_
#define V4D_BYTE_IO_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "v4d/status.h"

namespace v4d {

class ByteWriter {
 public:
  void u8(uint8_t v) { buffer_.push_back(v); }
  void u16(uint16_t v) { put_le(v, 2); }
  void u32(uint32_t v) { put_le(v, 4); }
  void u64(uint64_t v) { put_le(v, 8); }
  void i16(int16_t v) { u16(static_cast<uint16_t>(v)); }
  void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
  void i64(int64_t v) { u64(static_cast<uint64_t>(v)); }
  void f32(float v);
  void f64(double v);
  // Unsigned LEB128: 7 bits per byte, least significant first, high bit set on all but the last.
  void varint(uint64_t v);
  void bytes(std::span<const uint8_t> data) { buffer_.insert(buffer_.end(), data.begin(), data.end()); }
  void zeros(size_t n) { buffer_.resize(buffer_.size() + n, 0); }

  // Overwrites bytes already written (sizes and CRCs known only at the end of a section).
  void patch_u32(size_t offset, uint32_t v);
  void patch_u64(size_t offset, uint64_t v);

  size_t size() const { return buffer_.size(); }
  std::span<const uint8_t> data() const { return buffer_; }
  std::vector<uint8_t> take() { return std::move(buffer_); }

 private:
  void put_le(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) buffer_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  std::vector<uint8_t> buffer_;
};

class ByteReader {
 public:
  // `base_offset` is the absolute file offset of data[0], used in error messages.
  explicit ByteReader(std::span<const uint8_t> data, uint64_t base_offset = 0)
      : data_(data), base_(base_offset) {}

  // Each read names the field it reads, for the error message if the data ends first.
  uint8_t u8(const char* field) { return static_cast<uint8_t>(get_le(1, field)); }
  uint16_t u16(const char* field) { return static_cast<uint16_t>(get_le(2, field)); }
  uint32_t u32(const char* field) { return static_cast<uint32_t>(get_le(4, field)); }
  uint64_t u64(const char* field) { return get_le(8, field); }
  int16_t i16(const char* field) { return static_cast<int16_t>(u16(field)); }
  int32_t i32(const char* field) { return static_cast<int32_t>(u32(field)); }
  int64_t i64(const char* field) { return static_cast<int64_t>(u64(field)); }
  float f32(const char* field);
  double f64(const char* field);
  // Unsigned LEB128 of at most 10 bytes whose value fits 64 bits (else kCorrupt).
  uint64_t varint(const char* field);
  // A view of the next n bytes (empty on failure).
  std::span<const uint8_t> bytes(size_t n, const char* field);
  void skip(size_t n, const char* field) { (void)bytes(n, field); }

  // Fails with `code` at the current position unless `condition` holds. Returns condition && ok().
  bool check(bool condition, ErrorCode code, const char* field, const std::string& message);
  // The same, for a field read earlier at absolute offset `at`.
  bool check_at(bool condition, ErrorCode code, uint64_t at, const char* field, const std::string& message);
  // Fails with kCorrupt unless a Reserved field is zero ("reserved, must be zero").
  bool reserved_zero(uint64_t value, const char* field);

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  // Absolute offset of the next byte to read.
  uint64_t offset() const { return base_ + pos_; }
  size_t position() const { return pos_; }
  size_t remaining() const { return data_.size() - pos_; }

 private:
  uint64_t get_le(int n, const char* field);
  void fail(ErrorCode code, const char* field, const std::string& message);

  std::span<const uint8_t> data_;
  uint64_t base_;
  size_t pos_ = 0;
  Status status_;
};

}  // namespace v4d

#endif  // V4D_BYTE_IO_H_
