// Deflate (zlib format: RFC 1950 header + adler-32) helpers, by zlib.
//
// Inflation always goes into a buffer of a size declared by the file, and refuses to produce one
// byte more or less: a hostile stream cannot grow an allocation (no "zip bomb").
#ifndef V4D_DEFLATE_H_
#define V4D_DEFLATE_H_

#include <cstdint>
#include <span>
#include <vector>

#include "v4d/status.h"

namespace v4d {

// Compresses `data` at zlib level 0..9 (6 = zlib's default). Same input, level and zlib version
// → same bytes.
Result<std::vector<uint8_t>> deflate_compress(std::span<const uint8_t> data, int level = 6);

// Inflates `compressed` into exactly out.size() bytes. Errors: kCorrupt if the stream is invalid,
// would inflate past out.size(), ends with fewer bytes, or is followed by trailing bytes;
// kTruncated if the input ends inside the stream. `base_offset` is the file offset of
// compressed[0], for the error message.
Status inflate_exact(std::span<const uint8_t> compressed, std::span<uint8_t> out,
                     uint64_t base_offset = 0);

}  // namespace v4d

#endif  // V4D_DEFLATE_H_
