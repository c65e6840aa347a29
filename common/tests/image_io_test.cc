#include "v4d/image_io.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace v4d {
namespace {

using testing::TempDir;

ImageRgba8 gradient(uint32_t w, uint32_t h) {
  ImageRgba8 img(w, h);
  for (uint32_t y = 0; y < h; ++y) {
    for (uint32_t x = 0; x < w; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = static_cast<uint8_t>(x * 7);
      p[1] = static_cast<uint8_t>(y * 11);
      p[2] = static_cast<uint8_t>(x ^ y);
      p[3] = static_cast<uint8_t>(255 - x);
    }
  }
  return img;
}

TEST(Png, round_trips_rgba8_exactly) {
  TempDir dir;
  const ImageRgba8 img = gradient(37, 21);
  ASSERT_TRUE(write_png(img, dir / "g.png").ok());
  auto back = read_png(dir / "g.png");
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  EXPECT_EQ(*back, img);
}

TEST(Png, given_not_a_png_expect_corrupt_and_missing_expect_not_found) {
  TempDir dir;
  testing::write_bytes(dir / "bad.png", std::vector<uint8_t>(100, 7));
  EXPECT_EQ(read_png(dir / "bad.png").status().code(), ErrorCode::kCorrupt);
  EXPECT_EQ(read_png(dir / "none.png").status().code(), ErrorCode::kNotFound);
  auto full = testing::read_bytes(dir / "bad.png");
  // A real PNG cut in half.
  ASSERT_TRUE(write_png(gradient(64, 64), dir / "cut.png").ok());
  auto bytes = testing::read_bytes(dir / "cut.png");
  bytes.resize(bytes.size() / 2);
  testing::write_bytes(dir / "cut.png", bytes);
  EXPECT_FALSE(read_png(dir / "cut.png").ok());
}

TEST(Png, given_empty_image_expect_invalid_argument) {
  TempDir dir;
  EXPECT_EQ(write_png(ImageRgba8(), dir / "e.png").code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Exr, round_trips_float_exactly_and_half_within_half_precision) {
  TempDir dir;
  ImageRgbaF img(9, 5);
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = 0.01f * i - 0.2f + 1e-5f * i * i;
  ASSERT_TRUE(write_exr(img, dir / "f.exr", ExrPixelType::kFloat).ok());
  auto f = read_exr(dir / "f.exr");
  ASSERT_TRUE(f.ok()) << f.status().to_string();
  EXPECT_EQ(*f, img);

  ASSERT_TRUE(write_exr(img, dir / "h.exr", ExrPixelType::kHalf).ok());
  auto h = read_exr(dir / "h.exr");
  ASSERT_TRUE(h.ok());
  for (size_t i = 0; i < img.pixels.size(); ++i) {
    EXPECT_NEAR(h->pixels[i], img.pixels[i], std::fabs(img.pixels[i]) * 1e-3 + 1e-4);
  }
}

TEST(Exr, given_garbage_expect_corrupt) {
  TempDir dir;
  testing::write_bytes(dir / "bad.exr", std::vector<uint8_t>(64, 1));
  EXPECT_EQ(read_exr(dir / "bad.exr").status().code(), ErrorCode::kCorrupt);
}

TEST(ImageConversion, rounds_and_clamps) {
  ImageRgbaF f(1, 1);
  f.pixels = {-0.5f, 0.5f, 2.0f, 1.0f};
  const ImageRgba8 b = to_rgba8(f);
  EXPECT_EQ(b.pixels, (std::vector<uint8_t>{0, 128, 255, 255}));
  EXPECT_FLOAT_EQ(to_rgba_float(b).pixels[1], 128 / 255.0f);
}

}  // namespace
}  // namespace v4d
