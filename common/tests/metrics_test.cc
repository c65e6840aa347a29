#include "v4d/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace v4d {
namespace {

TEST(ErrorStats, matches_hand_computed_values) {
  const std::vector<uint16_t> ref = {0, 1, 2, 3}, test = {0, 1, 2, 5};
  ErrorAccumulator acc;
  acc.add<uint16_t>(ref, test);
  const ErrorStats s = acc.stats();
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.max_abs_error, 2.0);
  EXPECT_DOUBLE_EQ(s.rmse, 1.0);                       // sqrt(4 / 4)
  EXPECT_NEAR(s.psnr_db, 20 * std::log10(3.0), 1e-12);  // peak = range 3
  EXPECT_NEAR(acc.stats(255).psnr_db, 48.1308036, 1e-6);
}

TEST(ErrorStats, given_identical_signals_expect_infinite_psnr_and_zero_error) {
  const std::vector<float> a = {1.5f, -2.0f};
  ErrorAccumulator acc;
  acc.add<float>(a, a);
  EXPECT_EQ(acc.stats().max_abs_error, 0.0);
  EXPECT_TRUE(std::isinf(acc.stats().psnr_db));
}

TEST(ErrorStats, given_chunks_expect_same_as_whole) {
  const std::vector<int16_t> ref = {-5, 7, 100, 3, 3, 9}, test = {-4, 7, 90, 3, 1, 9};
  ErrorAccumulator whole, parts;
  whole.add<int16_t>(ref, test);
  parts.add<int16_t>(std::span(ref).first(2), std::span(test).first(2));
  parts.add<int16_t>(std::span(ref).subspan(2), std::span(test).subspan(2));
  EXPECT_DOUBLE_EQ(whole.stats().rmse, parts.stats().rmse);
  EXPECT_DOUBLE_EQ(whole.stats().max_abs_error, 10.0);
  EXPECT_DOUBLE_EQ(parts.stats().ref_min, -5);
  EXPECT_DOUBLE_EQ(parts.stats().ref_max, 100);
}

TEST(CompareVolumes, given_different_shapes_expect_invalid_argument) {
  Volume a(Dims{2, 2, 2}, VoxelType::kU8), b(Dims{2, 2, 3}, VoxelType::kU8);
  EXPECT_EQ(compare_volumes(a, b).status().code(), ErrorCode::kInvalidArgument);
  Volume c(Dims{2, 2, 2}, VoxelType::kU16);
  EXPECT_EQ(compare_volumes(a, c).status().code(), ErrorCode::kInvalidArgument);
}

TEST(CompareVolumes, given_u8_volumes_expect_their_error) {
  Volume a(Dims{2, 1, 1}, VoxelType::kU8), b(Dims{2, 1, 1}, VoxelType::kU8);
  a.voxels<uint8_t>()[0] = 10;
  a.voxels<uint8_t>()[1] = 250;
  b.voxels<uint8_t>()[0] = 13;
  b.voxels<uint8_t>()[1] = 250;
  auto s = compare_volumes(a, b);
  ASSERT_TRUE(s.ok());
  EXPECT_DOUBLE_EQ(s->max_abs_error, 3.0);
  EXPECT_DOUBLE_EQ(s->rmse, std::sqrt(4.5));
}

TEST(NormalizedEuclideanDistance, matches_the_thesis_definition) {
  // NED = sqrt(Σ(a−b)²) / M: four voxels each off by 1 → sqrt(4) / 4.
  const std::vector<uint8_t> a = {0, 0, 0, 0}, b = {1, 1, 1, 1};
  EXPECT_DOUBLE_EQ(normalized_euclidean_distance<uint8_t>(a, b), 0.5);
  const std::vector<float> c = {3, 0}, d = {0, 4};
  EXPECT_DOUBLE_EQ(normalized_euclidean_distance<float>(c, d), 2.5);  // 5 / 2
  EXPECT_DOUBLE_EQ(normalized_euclidean_distance<float>(c, c), 0.0);
}

TEST(ImageError, matches_hand_computed_e_a_and_e_t) {
  ImageRgba8 ref(2, 1), test(2, 1);
  // Pixel 0: |Δ| = 3, 6, 9 → D = 6. Pixel 1: |Δ| = 1, 1, 1 → D = 1. Alpha differs: ignored.
  uint8_t* r0 = ref.at(0, 0);
  uint8_t* t0 = test.at(0, 0);
  r0[0] = 10, r0[1] = 20, r0[2] = 30, r0[3] = 255;
  t0[0] = 13, t0[1] = 14, t0[2] = 39, t0[3] = 0;
  test.at(1, 0)[0] = 1, test.at(1, 0)[1] = 1, test.at(1, 0)[2] = 1;
  auto e = image_error(ref, test);
  ASSERT_TRUE(e.ok());
  EXPECT_DOUBLE_EQ(e->e_a, 7.0 / 255);  // (6 + 1) / (L_c − 1)
  EXPECT_DOUBLE_EQ(e->e_t, 1.0 / 255);  // max(6 − 5, 0) + max(1 − 5, 0)
  EXPECT_DOUBLE_EQ(e->max_pixel_error, 6.0);
  EXPECT_DOUBLE_EQ(image_error(ref, test, 0.0)->e_t, 7.0 / 255);
}

TEST(ImageError, given_different_sizes_expect_invalid_argument) {
  EXPECT_EQ(image_error(ImageRgba8(2, 2), ImageRgba8(2, 3)).status().code(),
            ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace v4d
