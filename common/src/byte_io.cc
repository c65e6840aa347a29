#include "v4d/byte_io.h"

#include <bit>
#include <cstring>

namespace v4d {

void ByteWriter::f32(float v) { u32(std::bit_cast<uint32_t>(v)); }
void ByteWriter::f64(double v) { u64(std::bit_cast<uint64_t>(v)); }

void ByteWriter::patch_u32(size_t offset, uint32_t v) {
  for (int i = 0; i < 4; ++i) buffer_.at(offset + i) = static_cast<uint8_t>(v >> (8 * i));
}
void ByteWriter::patch_u64(size_t offset, uint64_t v) {
  for (int i = 0; i < 8; ++i) buffer_.at(offset + i) = static_cast<uint8_t>(v >> (8 * i));
}

void ByteWriter::varint(uint64_t v) {
  while (v >= 0x80) {
    buffer_.push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  buffer_.push_back(static_cast<uint8_t>(v));
}

uint64_t ByteReader::varint(const char* field) {
  uint64_t v = 0;
  for (int shift = 0; shift < 70; shift += 7) {
    if (!ok()) return 0;
    if (pos_ >= data_.size()) {
      fail(ErrorCode::kTruncated, field, "data ends inside a varint");
      return 0;
    }
    const uint8_t b = data_[pos_++];
    // The tenth byte may only hold the top bit of a 64-bit value.
    if (shift == 63 && b > 1) {
      fail(ErrorCode::kCorrupt, field, "varint exceeds 64 bits");
      return 0;
    }
    v |= uint64_t{b & 0x7Fu} << shift;
    if ((b & 0x80) == 0) return v;
  }
  fail(ErrorCode::kCorrupt, field, "varint longer than 10 bytes");
  return 0;
}

float ByteReader::f32(const char* field) { return std::bit_cast<float>(u32(field)); }
double ByteReader::f64(const char* field) { return std::bit_cast<double>(u64(field)); }

void ByteReader::fail(ErrorCode code, const char* field, const std::string& message) {
  if (!status_.ok()) return;  // keep the first error: later ones are consequences
  status_ = Status(code, message, static_cast<int64_t>(offset()), field);
}

uint64_t ByteReader::get_le(int n, const char* field) {
  if (!ok()) return 0;
  if (remaining() < static_cast<size_t>(n)) {
    fail(ErrorCode::kTruncated,
         field, "needs " + std::to_string(n) + " bytes, " + std::to_string(remaining()) + " left");
    return 0;
  }
  uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= uint64_t{data_[pos_ + i]} << (8 * i);
  pos_ += n;
  return v;
}

std::span<const uint8_t> ByteReader::bytes(size_t n, const char* field) {
  if (!ok()) return {};
  if (remaining() < n) {
    fail(ErrorCode::kTruncated,
         field, "needs " + std::to_string(n) + " bytes, " + std::to_string(remaining()) + " left");
    return {};
  }
  auto out = data_.subspan(pos_, n);
  pos_ += n;
  return out;
}

bool ByteReader::check(bool condition, ErrorCode code, const char* field,
                       const std::string& message) {
  if (!condition) fail(code, field, message);
  return condition && ok();
}

bool ByteReader::check_at(bool condition, ErrorCode code, uint64_t at, const char* field,
                          const std::string& message) {
  if (!condition && status_.ok()) status_ = Status(code, message, static_cast<int64_t>(at), field);
  return condition && ok();
}

bool ByteReader::reserved_zero(uint64_t value, const char* field) {
  return check(value == 0, ErrorCode::kCorrupt, field, "reserved, must be zero");
}

}  // namespace v4d
