#include "v4d/zstd_frame.h"

#include <gtest/gtest.h>

#include "test_util.h"

#include <cstring>

namespace v4d {
namespace {

std::vector<uint8_t> sample(size_t n) { return testing::half_compressible_bytes(n, 777u); }

TEST(Zstd, round_trips_compresses_and_is_deterministic) {
  const auto data = sample(100000);
  auto packed = zstd_compress(data, 3);
  ASSERT_TRUE(packed.ok());
  EXPECT_LT(packed->size(), data.size() * 3 / 4);
  EXPECT_EQ(*zstd_compress(data, 3), *packed);
  std::vector<uint8_t> out(data.size());
  ASSERT_TRUE(zstd_decompress_exact(*packed, out).ok());
  EXPECT_EQ(out, data);
  EXPECT_EQ(zstd_compress(data, 0).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(zstd_compress(data, 20).status().code(), ErrorCode::kInvalidArgument);
}

TEST(Zstd, given_declared_size_other_than_the_buffer_expect_corrupt_without_writing_past_it) {
  const auto data = sample(5000);
  const auto packed = *zstd_compress(data, 3);
  std::vector<uint8_t> small(4999, 0xEE), large(5001);
  const Status s1 = zstd_decompress_exact(packed, small, 100);
  EXPECT_EQ(s1.code(), ErrorCode::kCorrupt);
  EXPECT_EQ(s1.byte_offset(), 100);
  EXPECT_EQ(zstd_decompress_exact(packed, large).code(), ErrorCode::kCorrupt);
}

TEST(Zstd, given_cut_frame_expect_truncated_and_trailing_or_garbage_bytes_expect_corrupt) {
  const auto data = sample(20000);
  const auto packed = *zstd_compress(data, 3);
  std::vector<uint8_t> out(data.size());
  for (size_t cut : {packed.size() / 2, packed.size() - 1}) {
    EXPECT_EQ(zstd_decompress_exact(std::span(packed).first(cut), out).code(), ErrorCode::kTruncated) << cut;
  }
  EXPECT_FALSE(zstd_decompress_exact(std::span(packed).first(3), out).ok());
  auto trailing = packed;
  trailing.push_back(0);
  const Status t = zstd_decompress_exact(trailing, out);
  EXPECT_EQ(t.code(), ErrorCode::kCorrupt);
  EXPECT_EQ(t.byte_offset(), static_cast<int64_t>(packed.size()));
  auto twice = packed;
  twice.insert(twice.end(), packed.begin(), packed.end());
  EXPECT_EQ(zstd_decompress_exact(twice, out).code(), ErrorCode::kCorrupt) << "one frame only";
  const std::vector<uint8_t> garbage(64, 0x5A);
  EXPECT_EQ(zstd_decompress_exact(garbage, out).code(), ErrorCode::kCorrupt);
}

TEST(Zstd, given_flipped_byte_expect_error_or_same_size_never_a_crash) {
  const auto data = sample(3000);
  const auto packed = *zstd_compress(data, 3);
  std::vector<uint8_t> out(data.size());
  for (size_t i = 0; i < packed.size(); ++i) {
    auto damaged = packed;
    damaged[i] ^= 0x41;
    (void)zstd_decompress_exact(damaged, out);  // no checksum: may decode other bytes; must not crash
  }
}

TEST(Zstd, given_highly_compressible_data_expect_it_within_the_expansion_bound) {
  const std::vector<uint8_t> zeros(1 << 20, 0);
  const auto packed = *zstd_compress(zeros, 19);
  EXPECT_GE(zstd_max_expansion(packed.size()), zeros.size());
}

}  // namespace
}  // namespace v4d
