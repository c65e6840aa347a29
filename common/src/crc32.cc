#include "v4d/crc32.h"

#include <zlib.h>

namespace v4d {

uint32_t crc32(std::span<const uint8_t> data, uint32_t crc) {
  // zlib returns 0 for a null buffer (its "initial value" call): an empty span must leave the
  // running CRC alone instead.
  if (data.empty()) return crc;
  // crc32_z takes a size_t length, so buffers over 4 GiB need no chunking.
  return static_cast<uint32_t>(::crc32_z(crc, data.data(), data.size()));
}

bool trailing_crc32_ok(std::span<const uint8_t> bytes) {
  if (bytes.size() < 4) return false;
  const uint8_t* t = bytes.data() + bytes.size() - 4;
  const uint32_t stored = uint32_t{t[0]} | uint32_t{t[1]} << 8 | uint32_t{t[2]} << 16 | uint32_t{t[3]} << 24;
  return stored == crc32(bytes.first(bytes.size() - 4));
}

}  // namespace v4d
