// Positional read access to a file or a buffer: read(offset, n) with no hidden file position, so
// seeking needs no state and a file, a memory buffer or a network range reader all fit.
#ifndef V4D_BYTE_SOURCE_H_
#define V4D_BYTE_SOURCE_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include "v4d/status.h"

namespace v4d {

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual uint64_t size() const = 0;
  // Fills `out` with the bytes at [offset, offset + out.size()). Reading past size() is
  // kTruncated (with the offset where the data ends); nothing partial is reported as success.
  virtual Status read(uint64_t offset, std::span<uint8_t> out) const = 0;
};

// A file opened for positional reads (pread). Thread-safe.
Result<std::unique_ptr<ByteSource>> open_file_source(const std::filesystem::path& path);
// A source over bytes it owns.
std::unique_ptr<ByteSource> make_memory_source(std::vector<uint8_t> bytes);

// Reads [offset, offset + n) into a new buffer, refusing n above max_bytes (kLimitExceeded)
// and ranges past the end (kTruncated) before allocating.
Result<std::vector<uint8_t>> read_range(const ByteSource& source, uint64_t offset, uint64_t n,
                                        uint64_t max_bytes = uint64_t{1} << 32);

// Whether the bytes at [offset, offset + bytes.size()) are `bytes`; false where they cannot be
// read. `scratch` holds them meanwhile (its memory kept by a caller that compares often): a
// decoder that recognizes a payload it decoded before reads the old one again rather than keep
// a copy of every payload.
bool holds_bytes_at(const ByteSource& source, uint64_t offset, std::span<const uint8_t> bytes, std::vector<uint8_t>& scratch);

// Reads a whole file (for small files: sidecars, images, test vectors), refusing files above
// max_bytes (kLimitExceeded) before allocating.
Result<std::vector<uint8_t>> read_file(const std::filesystem::path& path,
                                       uint64_t max_bytes = uint64_t{1} << 32);

}  // namespace v4d

#endif  // V4D_BYTE_SOURCE_H_
