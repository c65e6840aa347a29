#include "plot/line_plot.h"

#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "plot/bitmap_font.h"

namespace bench {
namespace {

using Rgb = std::array<uint8_t, 3>;
constexpr Rgb kWhite = {255, 255, 255};
constexpr Rgb kBlack = {0, 0, 0};
constexpr Rgb kRed = {220, 30, 30};
constexpr Rgb kBlue = {30, 60, 220};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

v4d::ImageRgba8 white_image(uint32_t w, uint32_t h) {
  v4d::ImageRgba8 image(w, h);
  fill_rect(image, 0, 0, w, h, kWhite);
  return image;
}

bool has_colour(const v4d::ImageRgba8& image, uint32_t x, uint32_t y, Rgb rgb) {
  const uint8_t* p = image.at(x, y);
  return p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2];
}

bool is_ink(const v4d::ImageRgba8& image, uint32_t x, uint32_t y) {
  return !has_colour(image, x, y, kWhite);
}

// Pixels of `rgb` in [x0, x1) × [y0, y1) (the whole image by default).
size_t count_colour(const v4d::ImageRgba8& image, Rgb rgb, uint32_t x0 = 0, uint32_t y0 = 0,
                    uint32_t x1 = UINT32_MAX, uint32_t y1 = UINT32_MAX) {
  size_t n = 0;
  for (uint32_t y = y0; y < std::min(y1, image.height); ++y) {
    for (uint32_t x = x0; x < std::min(x1, image.width); ++x) n += has_colour(image, x, y, rgb);
  }
  return n;
}

size_t count_ink(const v4d::ImageRgba8& image) {
  return size_t{image.width} * image.height - count_colour(image, kWhite);
}

// Whether `text`, as draw_text renders it, appears anywhere in `image` (dark on light, any colour):
// proves that tick labels and titles are drawn, and say what they should.
bool contains_text(const v4d::ImageRgba8& image, const std::string& text) {
  const uint32_t w = static_cast<uint32_t>(text_width(text)) - 1, h = kGlyphCellHeight - 1;
  v4d::ImageRgba8 glyphs = white_image(w, h);
  draw_text(glyphs, 0, 0, text, kBlack);
  const auto dark = [](const v4d::ImageRgba8& img, uint32_t x, uint32_t y) {
    const uint8_t* p = img.at(x, y);
    return p[0] + p[1] + p[2] < 3 * 128;
  };
  for (uint32_t y0 = 0; y0 + h <= image.height; ++y0) {
    for (uint32_t x0 = 0; x0 + w <= image.width; ++x0) {
      bool match = true;
      for (uint32_t y = 0; y < h && match; ++y) {
        for (uint32_t x = 0; x < w && match; ++x) {
          match = dark(glyphs, x, y) == dark(image, x0 + x, y0 + y);
        }
      }
      if (match) return true;
    }
  }
  return false;
}

// One character drawn alone in its cell, for comparing glyphs.
v4d::ImageRgba8 glyph_image(const std::string& utf8) {
  v4d::ImageRgba8 image = white_image(kGlyphCellWidth, kGlyphCellHeight);
  draw_text(image, 0, 0, utf8, kBlack);
  return image;
}

LinePlot two_series_plot() {
  LinePlot plot;
  plot.title = "bytes read per step";
  plot.y_label = "bytes";
  plot.series = {{"falling", kRed, {1e8, 3e7, 1e7, 1e6, 1e5, 1e4, 1e3}},
                 {"flat", kBlue, {5e4, 5e4, 5e4, 5e4, 5e4, 5e4, 5e4}}};
  return plot;
}

// ---- Font -------------------------------------------------------------------------------------

TEST(TextWidth, given_ascii_expect_six_pixels_per_character_times_scale) {
  EXPECT_EQ(text_width("abc"), 18);
  EXPECT_EQ(text_width("abc", 2), 36);
  EXPECT_EQ(text_width(""), 0);
  EXPECT_EQ(text_width("abc", 0), 18);  // scale < 1 counts as 1
}

TEST(TextWidth, given_multibyte_utf8_expect_one_cell_per_character) {
  EXPECT_EQ(text_width("\u00D7"), 6);       // ×, 2 bytes
  EXPECT_EQ(text_width("\u20AC"), 6);       // €, 3 bytes
  EXPECT_EQ(text_width("\U0001F600"), 6);   // emoji, 4 bytes
  EXPECT_EQ(text_width("64\u00B3 m"), 30);  // 64³ m
  // Malformed: a stray continuation byte, an invalid lead byte, a truncated sequence, an
  // overlong '/', a surrogate, beyond U+10FFFF: one cell per byte, and the ASCII after them
  // survives.
  EXPECT_EQ(text_width("\x80"), 6);
  EXPECT_EQ(text_width(std::string("\xFF") + "a"), 12);
  EXPECT_EQ(text_width(std::string("\xE2\x82") + "a"), 18);
  EXPECT_EQ(text_width("\xC0\xAF"), 12);
  EXPECT_EQ(text_width("\xED\xA0\x80"), 18);
  EXPECT_EQ(text_width("\xF4\x90\x80\x80"), 24);
}

TEST(DrawText, given_eight_expect_ink_inside_its_five_by_seven_box_only) {
  v4d::ImageRgba8 image = white_image(20, 20);
  draw_text(image, 3, 4, "8", kBlack);
  EXPECT_GT(count_colour(image, kBlack), 10u);
  EXPECT_EQ(count_colour(image, kBlack, 3, 4, 8, 11), count_colour(image, kBlack));
}

TEST(DrawText, given_a_space_expect_no_ink) {
  v4d::ImageRgba8 image = white_image(20, 20);
  draw_text(image, 3, 4, " ", kBlack);
  EXPECT_EQ(count_ink(image), 0u);
}

TEST(DrawText, given_each_printable_ascii_character_expect_a_distinct_visible_glyph) {
  std::vector<std::pair<char, v4d::ImageRgba8>> seen;
  for (char c = 0x21; c <= 0x7E; ++c) {
    const v4d::ImageRgba8 image = glyph_image(std::string(1, c));
    EXPECT_GT(count_ink(image), 0u) << "'" << c << "' is blank";
    for (const auto& [other, other_image] : seen) {
      EXPECT_NE(image, other_image) << "'" << c << "' looks like '" << other << "'";
    }
    seen.emplace_back(c, image);
  }
}

TEST(DrawText, given_times_and_superscript_three_expect_the_x_and_3_glyphs) {
  EXPECT_EQ(glyph_image("\u00D7"), glyph_image("x"));
  EXPECT_EQ(glyph_image("\u00B3"), glyph_image("3"));
}

TEST(DrawText, given_unknown_or_malformed_characters_expect_a_hollow_box) {
  const v4d::ImageRgba8 box = glyph_image("\u20AC");
  EXPECT_GT(count_ink(box), 0u);
  EXPECT_FALSE(is_ink(box, 2, 3));  // hollow
  EXPECT_EQ(glyph_image("\u4E2D"), box);
  EXPECT_EQ(glyph_image("\xFF"), box);
  for (char c = 0x20; c <= 0x7E; ++c) EXPECT_NE(glyph_image(std::string(1, c)), box) << c;
}

TEST(DrawText, given_scale_two_expect_every_font_pixel_as_a_two_by_two_block) {
  v4d::ImageRgba8 small = white_image(20, 20), large = white_image(40, 40);
  draw_text(small, 0, 0, "R", kBlack);
  draw_text(large, 0, 0, "R", kBlack, 2);
  for (uint32_t y = 0; y < 40; ++y) {
    for (uint32_t x = 0; x < 40; ++x) {
      ASSERT_EQ(is_ink(large, x, y), is_ink(small, x / 2, y / 2)) << x << "," << y;
    }
  }
}

TEST(DrawText, given_text_past_the_image_edges_expect_exactly_the_visible_part) {
  v4d::ImageRgba8 whole = white_image(30, 20);
  draw_text(whole, 10, 10, "8%", kBlack);
  v4d::ImageRgba8 clipped = white_image(8, 5);  // sees whole's [12, 20) × [13, 18)
  draw_text(clipped, -2, -3, "8%", kBlack);
  for (uint32_t y = 0; y < 5; ++y) {
    for (uint32_t x = 0; x < 8; ++x)
      EXPECT_EQ(is_ink(clipped, x, y), is_ink(whole, x + 12, y + 13));
  }
  // Far outside, or huge: nothing to draw, and no write out of bounds.
  v4d::ImageRgba8 image = white_image(10, 10);
  draw_text(image, INT_MAX - 3, 0, "abc", kBlack);
  draw_text(image, INT_MIN, INT_MIN, "abc", kBlack);
  draw_text(image, 0, INT_MAX, "abc", kBlack);
  draw_text(image, -1000, 0, "abc", kBlack);
  EXPECT_EQ(count_ink(image), 0u);
  draw_text(image, -5, -5, "W", kBlack, 1000);
  EXPECT_EQ(count_ink(image), 100u);  // one font pixel covers the whole image
  v4d::ImageRgba8 empty;
  draw_text(empty, 0, 0, "abc", kBlack);
  EXPECT_TRUE(empty.pixels.empty());
}

// ---- Plot -------------------------------------------------------------------------------------

TEST(FormatBytes, given_sizes_expect_decimal_units) {
  EXPECT_EQ(format_bytes(0), "0 B");
  EXPECT_EQ(format_bytes(1), "1 B");
  EXPECT_EQ(format_bytes(100), "100 B");
  EXPECT_EQ(format_bytes(999), "999 B");
  EXPECT_EQ(format_bytes(1e3), "1 kB");
  EXPECT_EQ(format_bytes(1e4), "10 kB");
  EXPECT_EQ(format_bytes(1e6), "1 MB");
  EXPECT_EQ(format_bytes(2.5e6), "2.5 MB");
  EXPECT_EQ(format_bytes(1e8), "100 MB");
  EXPECT_EQ(format_bytes(1e9), "1 GB");
  EXPECT_EQ(format_bytes(1e15), "1 PB");
  EXPECT_EQ(format_bytes(1e24), "1 YB");
  EXPECT_EQ(format_bytes(1e27), "1000 YB");
  EXPECT_EQ(format_bytes(-2e3), "-2 kB");
}

TEST(LinePlot, given_two_series_expect_lines_in_each_colour_on_white) {
  const LinePlot plot = two_series_plot();
  const v4d::ImageRgba8 image = draw_line_plot(plot);
  ASSERT_EQ(image.width, 800u);
  ASSERT_EQ(image.height, 480u);
  EXPECT_GT(count_colour(image, kRed), 500u);
  EXPECT_GT(count_colour(image, kBlue), 500u);
  EXPECT_GT(count_colour(image, kWhite), image.width * image.height / 2);
}

TEST(LinePlot, given_a_log_byte_axis_expect_decade_tick_labels_legend_and_axis_labels) {
  const v4d::ImageRgba8 image = draw_line_plot(two_series_plot());
  for (const char* label : {"1 kB", "10 kB", "100 kB", "1 MB", "10 MB", "100 MB"}) {
    EXPECT_TRUE(contains_text(image, label)) << label;
  }
  EXPECT_FALSE(contains_text(image, "100 B"));   // the data starts at 1 kB
  EXPECT_FALSE(contains_text(image, "1 GB"));    // and ends at 100 MB
  EXPECT_TRUE(contains_text(image, "falling"));  // legend
  EXPECT_TRUE(contains_text(image, "bytes"));    // y label
  EXPECT_TRUE(contains_text(image, "step"));     // x label
}

TEST(LinePlot, given_a_linear_axis_with_another_unit_expect_plain_numbers_from_zero) {
  LinePlot plot;
  plot.log_y = false;
  plot.y_unit = "ms";
  plot.series = {{"time", kRed, {600, 1000, 800}}};
  const v4d::ImageRgba8 image = draw_line_plot(plot);
  // 0 .. 1000 in steps of 200; without 0 it would be 600 .. 1000 in steps of 100.
  for (const char* label : {"200", "400", "1000"}) {
    EXPECT_TRUE(contains_text(image, label)) << label;
  }
  EXPECT_FALSE(contains_text(image, "700"));
  EXPECT_FALSE(contains_text(image, "1200"));
  EXPECT_FALSE(contains_text(image, "1 kB"));
}

TEST(LinePlot, given_tiny_values_on_a_log_axis_expect_their_decades_as_labels) {
  LinePlot plot;
  plot.y_unit = "s";
  plot.series = {{"latency", kRed, {1e-12, 1e-10, 1e-9}}};
  const v4d::ImageRgba8 image = draw_line_plot(plot);
  for (const char* label : {"1e-12", "1e-11", "1e-10", "1e-09"}) {
    EXPECT_TRUE(contains_text(image, label)) << label;
  }
}

TEST(LinePlot, given_log_axis_expect_larger_values_drawn_higher) {
  LinePlot plot;
  plot.series = {{"low", kRed, {1e3, 1e3, 1e3}}, {"high", kBlue, {1e8, 1e8, 1e8}}};
  const v4d::ImageRgba8 image = draw_line_plot(plot);
  const uint32_t x = image.width / 2;  // the middle step, left of the legend
  uint32_t low_row = 0, high_row = 0;
  for (uint32_t y = 0; y < image.height; ++y) {
    if (has_colour(image, x, y, kRed)) low_row = y;
    if (has_colour(image, x, y, kBlue)) high_row = y;
  }
  ASSERT_GT(low_row, 0u);
  ASSERT_GT(high_row, 0u);
  EXPECT_LT(high_row + 100, low_row);
}

TEST(LinePlot, given_a_series_without_data_expect_its_colour_in_the_top_right_legend_only) {
  LinePlot plot = two_series_plot();
  plot.series[1].y.clear();
  const v4d::ImageRgba8 image = draw_line_plot(plot);
  const size_t in_legend =
      count_colour(image, kBlue, image.width / 2, 0, image.width, image.height / 4);
  EXPECT_GT(in_legend, 20u);
  EXPECT_EQ(count_colour(image, kBlue), in_legend);
  EXPECT_GT(count_colour(image, kRed, image.width / 2, 0, image.width, image.height / 4), 20u);
}

TEST(LinePlot, given_non_positive_and_non_finite_values_on_a_log_axis_expect_them_skipped) {
  LinePlot with_bad_values = two_series_plot();
  with_bad_values.series[1].y = {0, -5, kNaN, kInf, -kInf, -1e300};
  LinePlot without = two_series_plot();
  without.series[1].y.clear();
  EXPECT_EQ(draw_line_plot(with_bad_values), draw_line_plot(without));
}

TEST(LinePlot, given_a_gap_in_a_series_expect_no_line_across_it) {
  LinePlot plot;
  plot.log_y = false;
  plot.series = {{"s", kRed, {5, 5, 5, 5, 5}}};
  const uint32_t middle = plot.width / 2;  // step 2, between steps 1 and 3
  EXPECT_GT(count_colour(draw_line_plot(plot), kRed, middle, 0, middle + 1), 0u);
  plot.series[0].y[2] = kNaN;
  const v4d::ImageRgba8 gap = draw_line_plot(plot);
  EXPECT_EQ(count_colour(gap, kRed, middle - 50, 0, middle + 50), 0u);
  EXPECT_GT(count_colour(gap, kRed), 100u);  // the rest is still there
}

TEST(LinePlot, given_data_under_the_legend_expect_the_y_range_to_make_room) {
  LinePlot plot;
  // Without room, 6e7 on a 1 kB .. 100 MB axis would run through the legend's rows.
  plot.series = {{"top", kRed, std::vector<double>(10, 6e7)}, {"bottom", kBlue, {1e3, 1e3}}};
  const v4d::ImageRgba8 image = draw_line_plot(plot);
  // The row where the flat red line runs must be red from its first pixel to its last: the
  // legend box does not cut it.
  uint32_t line_row = 0;
  size_t most = 0;
  for (uint32_t y = 0; y < image.height; ++y) {
    const size_t n = count_colour(image, kRed, 0, y, image.width, y + 1);
    if (n > most) {
      most = n;
      line_row = y;
    }
  }
  uint32_t first = image.width, last = 0;
  for (uint32_t x = 0; x < image.width; ++x) {
    if (!has_colour(image, x, line_row, kRed)) continue;
    first = std::min(first, x);
    last = x;
  }
  ASSERT_LT(first, last);
  EXPECT_GT(last - first, image.width / 2);
  EXPECT_EQ(most, last - first + 1u);
}

TEST(LinePlot, given_a_tiny_image_expect_the_lines_without_labels) {
  LinePlot plot = two_series_plot();
  plot.width = 40;
  plot.height = 30;
  const v4d::ImageRgba8 image = draw_line_plot(plot);
  ASSERT_EQ(image.width, 40u);
  ASSERT_EQ(image.height, 30u);
  EXPECT_GT(count_colour(image, kRed), 20u);
  EXPECT_GT(count_colour(image, kBlue), 20u);
}

TEST(LinePlot, given_degenerate_inputs_expect_an_opaque_image_of_the_requested_size) {
  const double kMax = std::numeric_limits<double>::max();
  const std::vector<std::vector<double>> values = {
      {},
      {42},
      {7, 7, 7, 7},
      {0, 0, 0},
      {-1, -2, 0},
      {kNaN, kInf, -kInf},
      {1e15, 1, 1e15},
      {-kMax, kMax, 0},
      {kMax, kMax},
      {std::numeric_limits<double>::denorm_min(), 1e-310},
      {1e-300, 1e300},
      std::vector<double>(5000, 1e6),
  };
  for (const bool log_y : {true, false}) {
    for (const std::vector<double>& y : values) {
      for (const auto& [w, h] : std::vector<std::pair<uint32_t, uint32_t>>{
               {800, 480}, {120, 90}, {40, 30}, {5, 5}, {1, 1}, {0, 0}, {600, 0}, {2000, 3}}) {
        LinePlot plot;
        plot.log_y = log_y;
        plot.width = w;
        plot.height = h;
        plot.title = std::string(300, 'T');  // wider than any of these images
        plot.series = {{"a", kRed, y}, {std::string(200, 'L'), kBlue, y}};
        const v4d::ImageRgba8 image = draw_line_plot(plot);
        ASSERT_EQ(image.width, w);
        ASSERT_EQ(image.height, h);
        for (size_t i = 3; i < image.pixels.size(); i += 4) ASSERT_EQ(image.pixels[i], 255);
      }
    }
  }
  LinePlot no_series;
  EXPECT_GT(count_ink(draw_line_plot(no_series)), 0u);  // the axes are still drawn
}

TEST(LinePlot, given_many_series_expect_the_legend_dropped_when_it_does_not_fit) {
  LinePlot plot;
  plot.height = 120;
  for (int i = 0; i < 30; ++i) {
    plot.series.push_back({"series " + std::to_string(i), {10, static_cast<uint8_t>(i), 200}, {}});
  }
  const v4d::ImageRgba8 image = draw_line_plot(plot);
  EXPECT_FALSE(contains_text(image, "series 0"));
}

TEST(LinePlot, given_the_same_plot_twice_expect_identical_pixels) {
  EXPECT_EQ(draw_line_plot(two_series_plot()), draw_line_plot(two_series_plot()));
}

}  // namespace
}  // namespace bench
