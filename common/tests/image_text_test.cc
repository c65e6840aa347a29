#include "v4d/image_text.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdlib>

namespace v4d {
namespace {

constexpr std::array<uint8_t, 4> kBackground = {32, 32, 32, 255};

ImageRgba8 solid(uint32_t w, uint32_t h) {
  ImageRgba8 img(w, h);
  for (size_t p = 0; p < img.pixels.size(); p += 4) {
    for (int c = 0; c < 4; ++c) img.pixels[p + c] = kBackground[c];
  }
  return img;
}

// Pixels inside [x0, x1) × [y0, y1) that differ from the background, and the brightest red there.
struct Changed {
  size_t count = 0;
  uint8_t brightest = 0;
};
Changed changed(const ImageRgba8& img, uint32_t x0, uint32_t y0, uint32_t x1, uint32_t y1) {
  Changed c;
  for (uint32_t y = y0; y < y1; ++y) {
    for (uint32_t x = x0; x < x1; ++x) {
      const uint8_t* p = img.at(x, y);
      if (p[0] != kBackground[0] || p[1] != kBackground[1] || p[2] != kBackground[2]) ++c.count;
      c.brightest = std::max(c.brightest, p[0]);
    }
  }
  return c;
}

// The tests need DejaVu Sans (fonts-dejavu-core, installed by scripts/bootstrap): without it
// they fail, they do not skip.
TEST(ImageText, GivenTheDefaultFontExpectTextToChangePixelsOnlyInTheLabelledRegion) {
  auto size = measure_text("t = 7", 14);
  ASSERT_TRUE(size.ok()) << size.status().to_string();
  const uint32_t w = (*size)[0], h = (*size)[1];
  EXPECT_GT(w, 14u);  // five glyphs, wider than one em
  EXPECT_GE(h, 14u);
  EXPECT_LT(h, 28u);

  ImageRgba8 img = solid(100, 60);
  ASSERT_TRUE(draw_text(img, 20, 10, "t = 7", 14).ok());
  // Inside the label's box: glyph strokes, some at full white.
  const Changed inside = changed(img, 20, 10, 20 + w, 10 + h);
  EXPECT_GT(inside.count, 20u);
  EXPECT_EQ(inside.brightest, 255);
  // Outside it (a pixel of slack for anti-aliasing at the box's edges): untouched.
  EXPECT_EQ(changed(img, 0, 0, 100, 9).count, 0u);
  EXPECT_EQ(changed(img, 0, 11 + h, 100, 60).count, 0u);
  EXPECT_EQ(changed(img, 0, 0, 19, 60).count, 0u);
  EXPECT_EQ(changed(img, 21 + w, 0, 100, 60).count, 0u);
}

TEST(ImageText, GivenDifferentTextExpectDifferentPixels) {
  ImageRgba8 a = solid(80, 24), b = solid(80, 24);
  ASSERT_TRUE(draw_text(a, 2, 2, "step 1", 14).ok());
  ASSERT_TRUE(draw_text(b, 2, 2, "step 2", 14).ok());
  EXPECT_NE(a, b);
  ImageRgba8 again = solid(80, 24);
  ASSERT_TRUE(draw_text(again, 2, 2, "step 1", 14).ok());
  EXPECT_EQ(a, again);  // deterministic
}

TEST(ImageText, GivenTextPastTheEdgesExpectItClippedNotACrash) {
  ImageRgba8 img = solid(16, 8);
  ASSERT_TRUE(draw_text(img, -10, -6, "MVD 1 % with reuse", 20).ok());
  ASSERT_TRUE(draw_text(img, 12, 5, "\xff\xfe broken UTF-8 \xe2\x82", 12).ok());
  EXPECT_GT(changed(img, 0, 0, 16, 8).count, 0u);
}

TEST(ImageText, GivenAMissingFontExpectNotFoundAndTheImageUnchanged) {
  ImageRgba8 img = solid(40, 20);
  const ImageRgba8 before = img;
  auto status = draw_text(img, 0, 0, "t = 0", 12, {255, 255, 255, 255}, "/nonexistent/font.ttf");
  EXPECT_EQ(status.code(), ErrorCode::kNotFound);
  EXPECT_NE(status.message().find("/nonexistent/font.ttf"), std::string::npos) << status.message();
  EXPECT_EQ(img, before);
  EXPECT_EQ(measure_text("t", 12, "/nonexistent/font.ttf").status().code(), ErrorCode::kNotFound);
  EXPECT_EQ(draw_text(img, 0, 0, "t", 0).code(), ErrorCode::kInvalidArgument);
}

TEST(ImageText, GivenAFileThatIsNoFontExpectInvalidArgument) {
  // This source file is a regular file FreeType cannot read as a face.
  EXPECT_EQ(measure_text("t", 12, __FILE__).status().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace v4d
