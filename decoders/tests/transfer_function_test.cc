#include "render/transfer_function.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace render
