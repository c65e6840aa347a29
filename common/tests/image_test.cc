#include "v4d/image.h"

#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace v4d {
namespace {

using Rgba = std::array<uint8_t, 4>;
constexpr Rgba kBackground = {32, 32, 32, 255};

ImageRgba8 solid(uint32_t w, uint32_t h, Rgba colour) {
  ImageRgba8 img(w, h);
  for (size_t p = 0; p < img.pixels.size(); p += 4) {
    for (int c = 0; c < 4; ++c) img.pixels[p + c] = colour[c];
  }
  return img;
}

Rgba pixel(const ImageRgba8& img, uint32_t x, uint32_t y) {
  const uint8_t* p = img.at(x, y);
  return {p[0], p[1], p[2], p[3]};
}

// Counts the pixels of `img` inside [x0, x0+w) × [y0, y0+h) that equal `colour`.
size_t count(const ImageRgba8& img, Rgba colour, uint32_t x0, uint32_t y0, uint32_t w, uint32_t h) {
  size_t n = 0;
  for (uint32_t y = y0; y < y0 + h; ++y) {
    for (uint32_t x = x0; x < x0 + w; ++x) n += pixel(img, x, y) == colour;
  }
  return n;
}

TEST(ContactSheet, given_no_tiles_expect_an_empty_image) {
  const ImageRgba8 sheet = contact_sheet({}, 3);
  EXPECT_EQ(sheet.width, 0u);
  EXPECT_EQ(sheet.height, 0u);
  EXPECT_TRUE(sheet.pixels.empty());
}

TEST(ContactSheet, given_equal_tiles_expect_a_grid_with_gaps_around_and_between_cells) {
  const Rgba red = {255, 0, 0, 255}, green = {0, 255, 0, 255}, blue = {0, 0, 255, 128};
  const ImageRgba8 sheet =
      contact_sheet({solid(5, 3, red), solid(5, 3, green), solid(5, 3, blue)}, 2, 2);
  // 2 columns, ceil(3/2) = 2 rows: 2·5 + 3·2 wide, 2·3 + 3·2 high.
  ASSERT_EQ(sheet.width, 16u);
  ASSERT_EQ(sheet.height, 12u);
  EXPECT_EQ(count(sheet, red, 2, 2, 5, 3), 15u);
  EXPECT_EQ(count(sheet, green, 9, 2, 5, 3), 15u);
  EXPECT_EQ(count(sheet, blue, 2, 7, 5, 3), 15u);
  // Everything else, the empty fourth cell included, is background.
  EXPECT_EQ(count(sheet, kBackground, 0, 0, 16, 12), 16u * 12 - 3 * 15);
  EXPECT_EQ(count(sheet, kBackground, 9, 7, 5, 3), 15u);
}

TEST(ContactSheet, given_tiles_of_different_sizes_expect_each_centred_in_a_max_size_cell) {
  const Rgba white = {255, 255, 255, 255}, grey = {128, 128, 128, 255};
  const Rgba back = {0, 0, 0, 0};
  const ImageRgba8 sheet = contact_sheet({solid(6, 2, white), solid(2, 5, grey)}, 2, 1, back);
  // Cells are 6×5.
  ASSERT_EQ(sheet.width, 2u * 6 + 3);
  ASSERT_EQ(sheet.height, 5u + 2);
  // The 6×2 tile: offset (0, floor(3/2) = 1) in the cell at (1, 1).
  EXPECT_EQ(count(sheet, white, 1, 2, 6, 2), 12u);
  EXPECT_EQ(pixel(sheet, 1, 1), back);
  EXPECT_EQ(pixel(sheet, 1, 4), back);
  // The 2×5 tile: offset (2, 0) in the cell at (8, 1).
  EXPECT_EQ(count(sheet, grey, 10, 1, 2, 5), 10u);
  EXPECT_EQ(count(sheet, back, 0, 0, sheet.width, sheet.height), 15u * 7 - 12 - 10);
}

TEST(ContactSheet, given_zero_columns_expect_a_near_square_grid) {
  std::vector<ImageRgba8> tiles(5, solid(1, 1, {9, 9, 9, 9}));
  // ceil(sqrt(5)) = 3 columns, 2 rows.
  const ImageRgba8 five = contact_sheet(tiles, 0, 0);
  EXPECT_EQ(five.width, 3u);
  EXPECT_EQ(five.height, 2u);
  tiles.resize(4);
  // A perfect square: exactly 2×2, not 3 columns.
  const ImageRgba8 four = contact_sheet(tiles, 0, 0);
  EXPECT_EQ(four.width, 2u);
  EXPECT_EQ(four.height, 2u);
  EXPECT_EQ(four, solid(2, 2, {9, 9, 9, 9}));
}

TEST(ContactSheet, given_one_column_expect_tiles_stacked_top_to_bottom_in_order) {
  const ImageRgba8 sheet =
      contact_sheet({solid(2, 2, {1, 1, 1, 1}), solid(2, 2, {2, 2, 2, 2})}, 1, 3);
  ASSERT_EQ(sheet.width, 2u + 2 * 3);
  ASSERT_EQ(sheet.height, 2u * 2 + 3 * 3);
  EXPECT_EQ(pixel(sheet, 3, 3), (Rgba{1, 1, 1, 1}));
  EXPECT_EQ(pixel(sheet, 3, 8), (Rgba{2, 2, 2, 2}));
  EXPECT_EQ(pixel(sheet, 0, 0), kBackground);
}

}  // namespace
}  // namespace v4d
