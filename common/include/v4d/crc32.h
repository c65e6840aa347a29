// CRC-32 (ISO-HDLC, the polynomial of zlib, gzip and PNG), computed by zlib.
#ifndef V4D_CRC32_H_
#define V4D_CRC32_H_

#include <cstdint>
#include <span>

namespace v4d {

// CRC-32 of `data`, continuing from `crc` (pass the previous result to checksum in pieces;
// 0 starts a new checksum). crc32("123456789") == 0xCBF43926.
uint32_t crc32(std::span<const uint8_t> data, uint32_t crc = 0);

}  // namespace v4d

#endif  // V4D_CRC32_H_
