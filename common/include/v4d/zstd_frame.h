// Zstandard frames (RFC 8878) for block payloads, by libzstd.
//
// zstd decodes about three times faster than inflate at a ratio as good or better on voxel
// planes, which is what lets a full-sequence decode outrun gunzip by the margins the project
// promises. Frames are written with their content size, without checksum or dictionary id (the
// container's CRC-32 covers them). Decompression goes into a buffer of the size the file declares
// and refuses one byte more or less, exactly like inflate_exact.
#ifndef V4D_ZSTD_FRAME_H_
#define V4D_ZSTD_FRAME_H_

#include <cstdint>
#include <span>
#include <vector>

#include "v4d/status.h"

namespace v4d {

// Compresses `data` into one frame at zstd level 1..19, single-threaded: same input, level and
// libzstd version → same bytes.
Result<std::vector<uint8_t>> zstd_compress(std::span<const uint8_t> data, int level = 3);

// Decompresses exactly one frame filling exactly out.size() bytes. Errors: kTruncated if the
// input ends inside the frame; kCorrupt for an invalid frame, a declared or actual content size
// other than out.size(), or bytes after the frame. `base_offset` is the file offset of
// compressed[0], for the error message.
Status zstd_decompress_exact(std::span<const uint8_t> compressed, std::span<uint8_t> out,
                             uint64_t base_offset = 0);

// The most a frame of `compressed_size` bytes can decompress to: a 3-byte RLE block header and
// one byte stand for up to 128 KiB.
uint64_t zstd_max_expansion(uint64_t compressed_size);

}  // namespace v4d

#endif  // V4D_ZSTD_FRAME_H_
