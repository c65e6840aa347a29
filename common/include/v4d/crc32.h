// CRC-32 (ISO-HDLC, the polynomial of zlib, gzip and PNG), computed by zlib.
#ifndef V4D_CRC32_H_
#define V4D_CRC32_H_

#include <cstdint>
#include <span>

namespace v4d {

// CRC-32 of `data`, continuing from `crc` (pass the previous result to checksum in pieces;
// 0 starts a new checksum). crc32("123456789") == 0xCBF43926.
uint32_t crc32(std::span<const uint8_t> data, uint32_t crc = 0);

// Whether the last 4 bytes of `bytes` are the little-endian CRC-32 of the bytes before them (the
// layout of every sealed section of both formats).
bool trailing_crc32_ok(std::span<const uint8_t> bytes);

}  // namespace v4d

#endif  // V4D_CRC32_H_
