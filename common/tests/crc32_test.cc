#include "v4d/crc32.h"

#include <gtest/gtest.h>

#include <string_view>

namespace v4d {
namespace {

std::span<const uint8_t> as_bytes(std::string_view s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

TEST(Crc32, matches_the_standard_check_value) {
  EXPECT_EQ(crc32(as_bytes("123456789")), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
  EXPECT_EQ(crc32(as_bytes("The quick brown fox jumps over the lazy dog")), 0x414FA339u);
}

TEST(Crc32, given_empty_piece_expect_running_crc_unchanged) {
  const uint32_t running = crc32(as_bytes("abc"));
  EXPECT_EQ(crc32(std::span<const uint8_t>(), running), running);
  std::vector<uint8_t> none;
  EXPECT_EQ(crc32(none, running), running);
}

TEST(Crc32, given_pieces_expect_same_as_whole) {
  const std::string_view text = "time-varying volume data, block by block";
  uint32_t crc = 0;
  for (size_t i = 0; i < text.size(); i += 7) crc = crc32(as_bytes(text.substr(i, 7)), crc);
  EXPECT_EQ(crc, crc32(as_bytes(text)));
}

}  // namespace
}  // namespace v4d
