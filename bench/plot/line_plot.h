// A self-contained line-chart rasterizer for benchmark reports ("bytes read per time step"):
// axes, ticks, grid, one polyline per series, legend and title, drawn into an RGBA image with the
// built-in bitmap font. No plotting library and no font files, so the plots build wherever the
// benchmarks do, and the same input always gives the same pixels.
#ifndef V4D_BENCH_PLOT_LINE_PLOT_H_
#define V4D_BENCH_PLOT_LINE_PLOT_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "v4d/image.h"

namespace bench {

struct Series {
  std::string label;           // shown in the legend
  std::array<uint8_t, 3> rgb;  // line and marker colour
  // y[i] is the value at x = i (time step i). Non-finite values, and values <= 0 on a log axis,
  // are skipped: the line has a gap there.
  std::vector<double> y;
};

struct LinePlot {
  std::string title;  // drawn at the top
  std::string x_label = "step", y_label;
  // Log axis: a tick every decade (every few decades when they are too close to label). Linear
  // axis: about 5 ticks at 1, 2 or 5 × 10^k spacing, always including 0.
  bool log_y = true;
  // "B": tick labels are decimal byte sizes (1 B, 10 B, 100 B, 1 kB, ..., 1 MB, ..., 1 GB).
  // Anything else: plain numbers (printf %g).
  std::string y_unit = "B";
  std::vector<Series> series;
  uint32_t width = 800, height = 480;
};

// White background, dark grey axes, light grid lines, x ticks at integer steps (at most about 10
// labels), each series as a 2-pixel polyline with square markers at its points, and a legend in
// the top-right corner of the plot area (the y range grows a little when the legend would hide
// data). Images too small for text get the lines alone. Never reads or writes out of bounds.
v4d::ImageRgba8 draw_line_plot(const LinePlot& plot);

// "0 B", "512 B", "1 kB", "2.5 MB", "1 GB", ... up to YB (decimal units, k = 1000): the y tick
// labels when y_unit is "B".
std::string format_bytes(double bytes);

}  // namespace bench

#endif  // V4D_BENCH_PLOT_LINE_PLOT_H_
