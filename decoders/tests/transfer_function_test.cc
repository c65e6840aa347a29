#include "render/transfer_function.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace render {
namespace {

TEST(TransferFunction, ParsesEvaluatesAndRoundTrips) {
  auto tf = parse_transfer_function(R"({"colour": [[0, 0, 0, 0], [100, 1, 0.5, 0.25]],
      "opacity": [[10, 0], [20, 1]], "gradient_opacity": [[0, 0], [5, 1]], "unit_distance": 2,
      "window": [0, 50], "shading": {"ambient": 0.1, "shininess": 8}})");
  ASSERT_TRUE(tf.ok()) << tf.status().to_string();
  EXPECT_DOUBLE_EQ(tf->opacity_at(5), 0);
  EXPECT_DOUBLE_EQ(tf->opacity_at(15), 0.5);
  EXPECT_DOUBLE_EQ(tf->opacity_at(30), 1);
  EXPECT_DOUBLE_EQ(tf->colour_at(50)[1], 0.25);
  EXPECT_DOUBLE_EQ(tf->gradient_factor_at(2.5), 0.5);
  EXPECT_DOUBLE_EQ(tf->shading.ambient, 0.1);
  EXPECT_DOUBLE_EQ(tf->shading.diffuse, 0.7);  // default kept
  auto again = parse_transfer_function(to_json(*tf));
  ASSERT_TRUE(again.ok()) << again.status().to_string();
  EXPECT_EQ(*again, *tf);
}

TEST(TransferFunction, ShadingFalseTurnsItOff) {
  auto tf = parse_transfer_function(R"({"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]], "shading": false})");
  ASSERT_TRUE(tf.ok());
  EXPECT_FALSE(tf->shading.enabled);
  EXPECT_EQ(*parse_transfer_function(to_json(*tf)), *tf);
}

TEST(TransferFunction, RejectsWhatTheSpecForbids) {
  const char* bad[] = {
      "not json",
      "[]",
      R"({"colour": [[0, 1, 1, 1]]})",                                            // no opacity
      R"({"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]], "extra": 1})",          // unknown key
      R"({"colour": [[0, 1, 1, 1]], "opacity": [[0, 1.5]]})",                     // out of [0, 1]
      R"({"colour": [[0, 1, 1, 1]], "opacity": [[5, 0], [5, 1]]})",               // not increasing
      R"({"colour": [[0, 1, 1]], "opacity": [[0, 1]]})",                          // 3 numbers
      R"({"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]], "unit_distance": 0})",
      R"({"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]], "window": [3, 3]})",
      R"({"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]], "shading": {"gloss": 1}})",
      R"({"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]], "shading": {"shininess": 0.5}})",
  };
  for (const char* text : bad) {
    auto tf = parse_transfer_function(text);
    EXPECT_FALSE(tf.ok()) << text;
    if (!tf.ok()) {
      EXPECT_EQ(tf.status().code(), v4d::ErrorCode::kInvalidArgument) << text;
    }
  }
}

TEST(TransferFunction, PresetsAreValidOverTheirRange) {
  for (const auto& name : preset_names()) {
    auto tf = preset_transfer_function(name, 100, 4000);
    ASSERT_TRUE(tf.ok()) << name;
    EXPECT_TRUE(tf->validate().ok()) << name;
    EXPECT_DOUBLE_EQ(tf->value_span()[0], 100) << name;
    EXPECT_DOUBLE_EQ(tf->value_span()[1], 4000) << name;
  }
  EXPECT_FALSE(preset_transfer_function("nope", 0, 1).ok());
  EXPECT_FALSE(preset_transfer_function("grey", 1, 1).ok());
}

// A volume of n voxels: `bulk` values spread evenly over [from, to], the rest at `outlier`.
template <class T>
v4d::Volume offset_volume(uint32_t n, uint32_t bulk, double from, double to, T outlier) {
  v4d::Volume volume(v4d::Dims{n, 1, 1}, v4d::voxel_type_of<T>());
  auto voxels = volume.voxels<T>();
  for (uint32_t i = 0; i < n; ++i) {
    voxels[i] = i < bulk ? static_cast<T>(from + (to - from) * i / (bulk - 1)) : outlier;
  }
  return volume;
}

TEST(TransferFunction, GivenIntegerVoxelsExpectExactPercentiles) {
  // 0..999 once each: rank floor(0.01 · 999) = 9 and floor(0.99 · 999) = 989.
  v4d::Volume volume(v4d::Dims{10, 10, 10}, v4d::VoxelType::kU16);
  for (uint32_t i = 0; i < 1000; ++i) volume.voxels<uint16_t>()[(i * 7) % 1000] = static_cast<uint16_t>(i);
  EXPECT_EQ(percentile_window(volume), (std::array<double, 2>{9, 989}));
  EXPECT_EQ(percentile_window(volume, 0, 1), (std::array<double, 2>{0, 999}));
}

TEST(TransferFunction, GivenAFewBrightOutliersExpectTheWindowOnTheBulk) {
  // MRI-like: values in [1000, 1400] with 0.5 % of voxels at 30000. The vessels preset over the
  // full range is clear below 0.55 · 30000 and so leaves the bulk invisible; the fitted window
  // spans it, with opacity rising over it.
  const auto volume = offset_volume<int16_t>(20000, 19900, 1000, 1400, 30000);
  const auto window = percentile_window(volume);
  EXPECT_NEAR(window[0], 1004, 1);
  EXPECT_NEAR(window[1], 1396, 1);
  auto tf = fitted_transfer_function(volume);
  ASSERT_TRUE(tf.ok()) << tf.status().to_string();
  EXPECT_TRUE(tf->validate().ok());
  EXPECT_EQ(tf->mip_window(), window);
  EXPECT_GT(tf->opacity_at(1300), 0.1);
  EXPECT_DOUBLE_EQ(tf->opacity_at(window[0]), 0);
  auto vessels = preset_transfer_function("vessels", 1000, 30000);
  EXPECT_EQ(vessels->opacity_at(1300), 0);
}

TEST(TransferFunction, GivenFloatVoxelsWithNanExpectThePercentilesOfTheFiniteOnes) {
  auto volume = offset_volume<float>(10000, 9000, -2.0, 2.0, std::nanf(""));
  volume.voxels<float>()[0] = std::numeric_limits<float>::infinity();
  const auto window = percentile_window(volume);
  EXPECT_NEAR(window[0], -1.96, 1e-3);
  EXPECT_NEAR(window[1], 1.96, 1e-3);
}

TEST(TransferFunction, GivenAMostlyConstantVolumeExpectAWindowUpToItsLargestValue) {
  // 99.5 % background at 0: both percentiles are 0, so the window reaches to the largest value.
  EXPECT_EQ(percentile_window(offset_volume<uint8_t>(1000, 5, 100, 200, 0)), (std::array<double, 2>{0, 200}));
  EXPECT_EQ(percentile_window(offset_volume<uint8_t>(100, 0, 0, 0, 7)), (std::array<double, 2>{7, 8}));
  EXPECT_FALSE(window_transfer_function(3, 3).ok());
}

}  // namespace
}  // namespace render
