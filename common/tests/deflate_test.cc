#include "v4d/deflate.h"

#include <gtest/gtest.h>

#include <chrono>

#include "test_util.h"

namespace v4d {
namespace {

std::vector<uint8_t> sample(size_t n) { return testing::half_compressible_bytes(n, 12345u); }

TEST(Deflate, round_trips_and_compresses) {
  const auto data = sample(100000);
  auto packed = deflate_compress(data);
  ASSERT_TRUE(packed.ok());
  EXPECT_LT(packed->size(), data.size());
  std::vector<uint8_t> out(data.size());
  ASSERT_TRUE(inflate_exact(*packed, out).ok());
  EXPECT_EQ(out, data);
}

TEST(Deflate, given_same_input_and_level_expect_same_bytes) {
  const auto data = sample(5000);
  EXPECT_EQ(*deflate_compress(data, 9), *deflate_compress(data, 9));
  auto empty = deflate_compress({});
  ASSERT_TRUE(empty.ok());
  std::vector<uint8_t> none;
  EXPECT_TRUE(inflate_exact(*empty, none).ok());
}

TEST(Deflate, given_bad_level_expect_invalid_argument) {
  EXPECT_EQ(deflate_compress(sample(10), 10).status().code(), ErrorCode::kInvalidArgument);
}

TEST(Inflate, given_stream_larger_than_declared_expect_corrupt_without_growing) {
  // A "bomb": 64 MiB of zeros packs into ~64 KiB. Declaring 1 KiB must fail fast, and the output
  // buffer is the caller's 1 KiB: nothing else is allocated.
  std::vector<uint8_t> zeros(64u << 20, 0);
  auto packed = deflate_compress(zeros);
  ASSERT_TRUE(packed.ok());
  std::vector<uint8_t> out(1024);
  const auto start = std::chrono::steady_clock::now();
  Status s = inflate_exact(*packed, out, 500);
  EXPECT_EQ(s.code(), ErrorCode::kCorrupt);
  EXPECT_NE(s.message().find("past its declared size"), std::string::npos);
  EXPECT_GE(s.byte_offset(), 500);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST(Inflate, given_stream_smaller_than_declared_expect_corrupt) {
  auto packed = deflate_compress(sample(100));
  std::vector<uint8_t> out(101);
  EXPECT_EQ(inflate_exact(*packed, out).code(), ErrorCode::kCorrupt);
}

TEST(Inflate, given_cut_stream_expect_truncated) {
  const auto data = sample(10000);
  auto packed = deflate_compress(data);
  std::vector<uint8_t> out(data.size());
  for (size_t cut : {size_t{0}, size_t{1}, size_t{2}, packed->size() / 2, packed->size() - 1}) {
    std::span<const uint8_t> partial(packed->data(), cut);
    EXPECT_EQ(inflate_exact(partial, out).code(), ErrorCode::kTruncated) << "cut at " << cut;
  }
}

TEST(Inflate, given_garbage_or_trailing_bytes_expect_corrupt) {
  std::vector<uint8_t> garbage(100, 0xAB);
  std::vector<uint8_t> out(100);
  EXPECT_EQ(inflate_exact(garbage, out).code(), ErrorCode::kCorrupt);

  const auto data = sample(100);
  auto packed = *deflate_compress(data);
  packed.push_back(0);
  EXPECT_EQ(inflate_exact(packed, out).code(), ErrorCode::kCorrupt);
}

TEST(Inflate, given_flipped_byte_expect_error_never_wrong_data) {
  const auto data = sample(2000);
  const auto packed = *deflate_compress(data);
  for (size_t i = 0; i < packed.size(); ++i) {
    auto damaged = packed;
    damaged[i] ^= 0x55;
    std::vector<uint8_t> out(data.size());
    Status s = inflate_exact(damaged, out);
    if (s.ok()) {
      EXPECT_EQ(out, data) << "flip at " << i;  // adler-32 catches what deflate does not
    }
  }
}

}  // namespace
}  // namespace v4d
