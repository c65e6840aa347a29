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

}  // namespace v4d
