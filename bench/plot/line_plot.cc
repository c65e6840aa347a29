#include "plot/line_plot.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <utility>

#include "plot/bitmap_font.h"

namespace bench {
namespace {

using Rgb = std::array<uint8_t, 3>;
constexpr Rgb kBackground = {255, 255, 255};
constexpr Rgb kAxisColour = {64, 64, 64};
constexpr Rgb kTextColour = {40, 40, 40};
constexpr Rgb kGridColour = {228, 228, 228};
constexpr Rgb kLegendBorder = {170, 170, 170};

constexpr int kPad = 6;              // image edge to the outermost text
constexpr int kTickLength = 4;       // major tick marks, outside the plot area
constexpr int kMinorTickLength = 2;  // log axis marks at 2..9 × 10^k
constexpr int kLabelGap = 3;         // tick mark to its label
constexpr int kTextRowGap = 4;       // between stacked lines of text
// Vertical pixels per y tick label.
constexpr int kMinTickSpacing = kGlyphCellHeight + 6;
constexpr int kMinMarkerSpacing = 6;  // closer points get no markers: they would merge into a bar
constexpr int kMaxXLabels = 10;
// Below these plot-area sizes the labels would crowd out the data: draw the lines alone.
constexpr int kMinTextPlotWidth = 48, kMinTextPlotHeight = 32;

struct Point {
  int x, y;
};

// Pixel bounds, inclusive.
struct Rect {
  int x0, y0, x1, y1;
};

// ---- Numbers ----------------------------------------------------------------------------------

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

double pow10(int64_t k) { return std::pow(10.0, static_cast<double>(k)); }

// floor(log10(v)) for finite v > 0, corrected where log10 rounds across a power of ten.
int64_t floor_log10(double v) {
  int64_t k = static_cast<int64_t>(std::floor(std::log10(v)));
  if (pow10(k) > v) {
    --k;
  } else if (pow10(k + 1) <= v) {
    ++k;
  }
  return k;
}

int64_t ceil_log10(double v) {
  const int64_t k = floor_log10(v);
  return pow10(k) < v ? k + 1 : k;
}

// The smallest 1, 2 or 5 × 10^k that is >= raw (finite, >= 1e-300).
double nice_step(double raw) {
  const double base = pow10(floor_log10(raw));
  for (double multiple : {1.0, 2.0, 5.0}) {
    if (multiple * base >= raw) return multiple * base;
  }
  return 10 * base;
}

int64_t nice_integer_step(int64_t index) {  // 1, 2, 5, 10, 20, 50, ... for index 0, 1, 2, ...
  constexpr int64_t kMultiples[] = {1, 2, 5};
  int64_t base = 1;
  for (int64_t decade = index / 3; decade > 0; --decade) base *= 10;
  return kMultiples[index % 3] * base;
}

bool plottable(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

bool byte_unit(const LinePlot& plot) { return plot.y_unit == "B"; }

// ---- Axes -------------------------------------------------------------------------------------

struct Tick {
  double at;  // axis position: the value, or log10 of the value on a log axis
  std::string label;
};

struct YAxis {
  bool log = false;
  double lo = 0, hi = 1;      // axis positions of the bottom and top edges, lo < hi
  int64_t intervals = 1;      // between evenly spaced tick positions from lo to hi, before thinning
  std::vector<Tick> ticks;    // labelled, each with a grid line
  std::vector<double> minor;  // short unlabelled marks (log axis: 2..9 × 10^k)

  double position(double value) const { return log ? std::log10(value) : value; }
  // 0 at the bottom edge, 1 at the top. Halving first keeps hi - lo finite even when the data
  // spans nearly ±DBL_MAX.
  double fraction(double at) const { return (at * 0.5 - lo * 0.5) / (hi * 0.5 - lo * 0.5); }
};

struct XAxis {
  int64_t max_step = 1;   // the right edge; the left edge is step 0
  int64_t tick_step = 1;  // ticks at multiples of this
};

struct ValueRange {
  double min = 0, max = 0;
  bool any = false;
};

ValueRange plottable_range(const LinePlot& plot) {
  ValueRange range;
  for (const Series& series : plot.series) {
    for (double v : series.y) {
      if (!plottable(v, plot.log_y)) continue;
      range.min = range.any ? std::min(range.min, v) : v;
      range.max = range.any ? std::max(range.max, v) : v;
      range.any = true;
    }
  }
  return range;
}

// Ticks sit at k·step (axis positions) for integer k in [k_lo, k_hi + headroom]; the axis spans
// exactly those. `headroom` extra ticks at the top make room for the legend.
YAxis make_y_axis(const LinePlot& plot, int plot_height, int64_t headroom) {
  YAxis axis;
  axis.log = plot.log_y;
  const ValueRange range = plottable_range(plot);
  int64_t k_lo = 0, k_hi = 1;
  double step = 1;
  if (axis.log) {
    if (range.any) {
      k_lo = floor_log10(range.min);
      k_hi = ceil_log10(range.max);
      if (k_lo == k_hi) {  // all values one power of ten: centre it in two decades
        --k_lo;
        ++k_hi;
      }
    }
  } else {
    const double lo = range.any ? std::min(range.min, 0.0) : 0.0;
    double hi = range.any ? std::max(range.max, 0.0) : 1.0;
    if (!(hi * 0.2 - lo * 0.2 >= 1e-300)) hi = lo + 1;  // all zero (or denormal): a unit range
    // About 5 ticks, fewer where the plot is too short to label that many.
    const double span = hi * 0.5 - lo * 0.5;  // half the span: finite for any finite data
    const double min_ticks_step = span * 2 * kMinTickSpacing / std::max(plot_height, 1);
    step = nice_step(std::max(span * 0.4, std::isfinite(min_ticks_step) ? min_ticks_step : 0.0));
    k_lo = static_cast<int64_t>(std::floor(lo / step));
    k_hi = static_cast<int64_t>(std::ceil(hi / step));
  }
  k_hi += headroom;
  axis.intervals = k_hi - k_lo;
  const auto at = [&](int64_t k) { return static_cast<double>(k) * step; };
  axis.lo = at(k_lo);
  axis.hi = at(k_hi);
  if (!std::isfinite(axis.lo) || !std::isfinite(axis.hi)) {  // a tick past ±DBL_MAX
    axis.lo = std::isfinite(axis.lo) ? axis.lo : range.min;
    axis.hi = std::isfinite(axis.hi) ? axis.hi : range.max;
  }

  // Linear steps already keep labels apart; decades may need thinning (1e-300 .. 1e300).
  const double pixels_per_k =
      static_cast<double>(std::max(plot_height, 1)) / static_cast<double>(axis.intervals);
  int64_t stride =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil(kMinTickSpacing / pixels_per_k)));
  // Thinned byte decades at multiples of 3 are the unit steps: 1 B, 1 kB, 1 MB, ...
  if (axis.log && stride > 1 && byte_unit(plot)) stride = (stride + 2) / 3 * 3;
  for (int64_t k = k_lo; k <= k_hi; ++k) {
    const double position = at(k);
    if (k % stride != 0 || !(position >= axis.lo && position <= axis.hi)) continue;
    double value = axis.log ? pow10(k) : position;
    if (!axis.log && std::fabs(value) < step * 1e-9) value = 0;  // no "-0" or "1e-17" from k·step
    axis.ticks.push_back({position, byte_unit(plot) ? format_bytes(value) : format_number(value)});
  }
  if (axis.log && pixels_per_k >= 3 * kMinTickSpacing) {
    for (int64_t k = k_lo; k < k_hi; ++k) {
      for (int m = 2; m <= 9; ++m) axis.minor.push_back(at(k) + std::log10(m));
    }
  }
  return axis;
}

// The smallest 1, 2, 5 × 10^k step that gives at most kMaxXLabels labels, none touching the next.
int64_t x_tick_step(int64_t max_step, int plot_width, int label_width) {
  const double pixels_per_step = static_cast<double>(plot_width) / static_cast<double>(max_step);
  for (int64_t index = 0;; ++index) {
    const int64_t step = nice_integer_step(index);
    const bool few_enough = max_step / step + 1 <= kMaxXLabels;
    const bool apart = static_cast<double>(step) * pixels_per_step >= label_width + kGlyphCellWidth;
    if ((few_enough && apart) || step >= max_step) return step;
  }
}

// ---- Layout -----------------------------------------------------------------------------------

struct Layout {
  bool text = false;  // false: the image is too small for labels, legend and title
  Rect frame{};       // the plot area; the axes run along its left and bottom edges
  YAxis y;
  XAxis x;
  int title_scale = 1, title_y = 0, y_label_y = 0, x_label_y = 0;
};

int clamp_to_int(uint32_t v) { return static_cast<int>(std::min<uint32_t>(v, INT_MAX / 2)); }

Layout make_layout(const LinePlot& plot, bool text, int64_t headroom) {
  const int width = clamp_to_int(plot.width), height = clamp_to_int(plot.height);
  Layout layout;
  layout.text = text;
  size_t longest = 0;
  for (const Series& series : plot.series) longest = std::max(longest, series.y.size());
  layout.x.max_step = std::max<int64_t>(static_cast<int64_t>(longest) - 1, 1);
  const std::string last_step = std::to_string(layout.x.max_step);

  if (!text) {
    // Room for the 2-pixel lines and markers at the edges.
    layout.frame = {2, 2, width - 3, height - 3};
    layout.y = make_y_axis(plot, layout.frame.y1 - layout.frame.y0, headroom);
    layout.x.tick_step = x_tick_step(layout.x.max_step, layout.frame.x1 - layout.frame.x0, 0);
    return layout;
  }

  int y = kPad;
  if (!plot.title.empty()) {
    // Double size where it fits and the image is tall enough to spare the rows.
    const bool large = plot.height >= 240 && text_width(plot.title, 2) <= width - 2 * kPad;
    layout.title_scale = large ? 2 : 1;
    layout.title_y = y;
    y += kGlyphCellHeight * layout.title_scale + kTextRowGap + 2;
  }
  if (!plot.y_label.empty()) {
    layout.y_label_y = y;
    y += kGlyphCellHeight + kTextRowGap;
  }
  layout.frame.y0 = y + kGlyphCellHeight / 2;  // the top tick label is centred on the top edge
  const int x_tick_labels_height = kTickLength + kLabelGap + kGlyphCellHeight;
  const int x_label_height = plot.x_label.empty() ? 0 : kTextRowGap + kGlyphCellHeight;
  layout.frame.y1 = height - 1 - kPad - x_label_height - x_tick_labels_height;
  layout.x_label_y = layout.frame.y1 + x_tick_labels_height + kTextRowGap;

  layout.y = make_y_axis(plot, layout.frame.y1 - layout.frame.y0, headroom);
  int widest_y_label = 0;
  for (const Tick& tick : layout.y.ticks) {
    widest_y_label = std::max(widest_y_label, text_width(tick.label));
  }
  layout.frame.x0 = kPad + widest_y_label + kLabelGap + kTickLength;
  // The last x label is centred on the right edge.
  layout.frame.x1 = width - 1 - std::max(2 * kPad, text_width(last_step) / 2 + kPad);
  layout.x.tick_step =
      x_tick_step(layout.x.max_step, layout.frame.x1 - layout.frame.x0, text_width(last_step));
  return layout;
}

int x_pixel(const Layout& layout, int64_t step) {
  const double t = static_cast<double>(step) / static_cast<double>(layout.x.max_step);
  return layout.frame.x0 + static_cast<int>(std::lround(t * (layout.frame.x1 - layout.frame.x0)));
}

int y_pixel(const Layout& layout, double at) {
  double t = layout.y.fraction(at);
  t = std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0);
  return layout.frame.y1 - static_cast<int>(std::lround(t * (layout.frame.y1 - layout.frame.y0)));
}

// Pixel positions of a series' points; nullopt where the value is skipped (a gap).
std::vector<std::optional<Point>> series_points(const Series& series, const Layout& layout) {
  std::vector<std::optional<Point>> points(series.y.size());
  for (size_t i = 0; i < series.y.size(); ++i) {
    const double v = series.y[i];
    if (!plottable(v, layout.y.log)) continue;
    points[i] =
        Point{x_pixel(layout, static_cast<int64_t>(i)), y_pixel(layout, layout.y.position(v))};
  }
  return points;
}

// ---- Legend -----------------------------------------------------------------------------------

constexpr int kLegendPad = 5, kLegendInset = 6, kSwatchWidth = 14, kSwatchHeight = 5,
              kSwatchGap = 5, kLegendRow = kGlyphCellHeight + 4;

// The legend's box in the top-right corner of the plot area, or nullopt when there is no series
// or the box does not fit.
std::optional<Rect> legend_box(const LinePlot& plot, const Layout& layout) {
  if (!layout.text || plot.series.empty()) return std::nullopt;
  int widest_label = 0;
  for (const Series& series : plot.series) {
    widest_label = std::max(widest_label, text_width(series.label));
  }
  const int64_t rows = static_cast<int64_t>(plot.series.size());
  const int64_t w = 2 * kLegendPad + kSwatchWidth + kSwatchGap + widest_label - 1;
  const int64_t h = 2 * kLegendPad + rows * kLegendRow - (kLegendRow - kGlyphCellHeight) - 1;
  const Rect& f = layout.frame;
  if (w > f.x1 - f.x0 - 2 * kLegendInset || h > f.y1 - f.y0 - 2 * kLegendInset) return std::nullopt;
  const int x1 = f.x1 - kLegendInset, y0 = f.y0 + kLegendInset;
  return Rect{x1 - static_cast<int>(w), y0, x1, y0 + static_cast<int>(h)};
}

// Whether the segment a-b (a point when a == b) passes through r.
bool segment_hits(Point a, Point b, const Rect& r) {
  if (a.x > b.x) std::swap(a, b);
  if (b.x < r.x0 || a.x > r.x1) return false;
  double y_enter = a.y, y_leave = b.y;
  if (a.x != b.x) {  // the segment's heights where it enters and leaves the box's columns
    const auto y_at = [&](int x) {
      return a.y + static_cast<double>(b.y - a.y) * (x - a.x) / (b.x - a.x);
    };
    y_enter = y_at(std::max(a.x, r.x0));
    y_leave = y_at(std::min(b.x, r.x1));
  }
  return std::max(y_enter, y_leave) >= r.y0 && std::min(y_enter, y_leave) <= r.y1;
}

bool legend_hides_data(const LinePlot& plot, const Layout& layout, const Rect& box) {
  constexpr int kClearance = 4;  // markers and the 2-pixel line reach past the point itself
  const Rect near_box = {box.x0 - kClearance, box.y0 - kClearance, box.x1 + kClearance,
                         box.y1 + kClearance};
  for (const Series& series : plot.series) {
    const std::vector<std::optional<Point>> points = series_points(series, layout);
    for (size_t i = 0; i < points.size(); ++i) {
      if (!points[i]) continue;
      const Point from = i > 0 && points[i - 1] ? *points[i - 1] : *points[i];
      if (segment_hits(from, *points[i], near_box)) return true;
    }
  }
  return false;
}

// Labels when they fit, then the fewest extra y ticks that keep the legend off the data. The data
// keeps at least 2/3 of the height: beyond that the legend may cover some of it instead.
// nullopt: not even the lines fit.
std::optional<Layout> choose_layout(const LinePlot& plot) {
  const auto fits = [](const Layout& layout, int min_width, int min_height) {
    return layout.frame.x1 - layout.frame.x0 >= min_width &&
           layout.frame.y1 - layout.frame.y0 >= min_height;
  };
  Layout layout = make_layout(plot, true, 0);
  if (!fits(layout, kMinTextPlotWidth, kMinTextPlotHeight)) {
    layout = make_layout(plot, false, 0);
    return fits(layout, 1, 1) ? std::optional<Layout>(layout) : std::nullopt;
  }
  const int64_t max_headroom = std::max<int64_t>(1, layout.y.intervals / 2);
  for (int64_t headroom = 0; headroom <= max_headroom; ++headroom) {
    Layout candidate = headroom == 0 ? layout : make_layout(plot, true, headroom);
    const std::optional<Rect> box = legend_box(plot, candidate);
    if (!box || !legend_hides_data(plot, candidate, *box)) return candidate;
  }
  return layout;
}

// ---- Drawing ----------------------------------------------------------------------------------

void draw_segment(v4d::ImageRgba8& image, Point a, Point b, Rgb rgb) {
  // Bresenham, with a 2×2 brush for the 2-pixel line.
  const int dx = std::abs(b.x - a.x), dy = -std::abs(b.y - a.y);
  const int sx = a.x < b.x ? 1 : -1, sy = a.y < b.y ? 1 : -1;
  int64_t error = int64_t{dx} + dy;
  for (;;) {
    fill_rect(image, a.x, a.y, 2, 2, rgb);
    if (a.x == b.x && a.y == b.y) return;
    const int64_t twice = 2 * error;
    if (twice >= dy) {
      error += dy;
      a.x += sx;
    }
    if (twice <= dx) {
      error += dx;
      a.y += sy;
    }
  }
}

// A 6×6 square centred on the 2-pixel line through p (which covers p.x, p.x + 1).
void draw_marker(v4d::ImageRgba8& image, Point p, Rgb rgb) {
  fill_rect(image, p.x - 2, p.y - 2, 6, 6, rgb);
}

void draw_series(v4d::ImageRgba8& image, const Series& series, const Layout& layout) {
  const std::vector<std::optional<Point>> points = series_points(series, layout);
  const bool markers = (layout.frame.x1 - layout.frame.x0) / layout.x.max_step >= kMinMarkerSpacing;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i]) continue;
    const bool after_gap = i == 0 || !points[i - 1];
    const bool before_gap = i + 1 == points.size() || !points[i + 1];
    if (!after_gap) draw_segment(image, *points[i - 1], *points[i], series.rgb);
    // An isolated point would be invisible without its marker.
    if (markers || (after_gap && before_gap)) draw_marker(image, *points[i], series.rgb);
  }
}

void draw_grid(v4d::ImageRgba8& image, const Layout& layout) {
  const Rect& f = layout.frame;
  for (const Tick& tick : layout.y.ticks) {
    fill_rect(image, f.x0, y_pixel(layout, tick.at), f.x1 - f.x0 + 1, 1, kGridColour);
  }
  for (int64_t step = 0; step <= layout.x.max_step; step += layout.x.tick_step) {
    fill_rect(image, x_pixel(layout, step), f.y0, 1, f.y1 - f.y0 + 1, kGridColour);
  }
}

void draw_axes(v4d::ImageRgba8& image, const Layout& layout) {
  const Rect& f = layout.frame;
  fill_rect(image, f.x0, f.y0, 1, f.y1 - f.y0 + 1, kAxisColour);
  fill_rect(image, f.x0, f.y1, f.x1 - f.x0 + 1, 1, kAxisColour);
  if (!layout.text) return;
  for (double at : layout.y.minor) {
    fill_rect(image, f.x0 - kMinorTickLength, y_pixel(layout, at), kMinorTickLength, 1,
              kAxisColour);
  }
  for (const Tick& tick : layout.y.ticks) {
    const int y = y_pixel(layout, tick.at);
    fill_rect(image, f.x0 - kTickLength, y, kTickLength, 1, kAxisColour);
    // Right-aligned (the cell's trailing spacing column excluded), centred on the 7-row glyphs.
    const int x = f.x0 - kTickLength - kLabelGap - text_width(tick.label) + 1;
    draw_text(image, x, y - 3, tick.label, kTextColour);
  }
  for (int64_t step = 0; step <= layout.x.max_step; step += layout.x.tick_step) {
    const int x = x_pixel(layout, step);
    fill_rect(image, x, f.y1 + 1, 1, kTickLength, kAxisColour);
    const std::string label = std::to_string(step);
    draw_text(image, x - (text_width(label) - 1) / 2, f.y1 + 1 + kTickLength + kLabelGap, label,
              kTextColour);
  }
}

void draw_legend(v4d::ImageRgba8& image, const LinePlot& plot, const Rect& box) {
  fill_rect(image, box.x0, box.y0, box.x1 - box.x0 + 1, box.y1 - box.y0 + 1, kLegendBorder);
  fill_rect(image, box.x0 + 1, box.y0 + 1, box.x1 - box.x0 - 1, box.y1 - box.y0 - 1, kBackground);
  int y = box.y0 + kLegendPad;
  for (const Series& series : plot.series) {
    const int x = box.x0 + kLegendPad;
    fill_rect(image, x, y + (kGlyphCellHeight - 1 - kSwatchHeight) / 2, kSwatchWidth, kSwatchHeight,
              series.rgb);
    draw_text(image, x + kSwatchWidth + kSwatchGap, y, series.label, kTextColour);
    y += kLegendRow;
  }
}

void draw_labels(v4d::ImageRgba8& image, const LinePlot& plot, const Layout& layout) {
  const int width = clamp_to_int(plot.width);
  // Centred, or flush left when wider than the image (the end is clipped, the start stays).
  const auto centred = [](int centre, int text_w) { return std::max(kPad, centre - text_w / 2); };
  draw_text(image, centred(width / 2, text_width(plot.title, layout.title_scale)), layout.title_y,
            plot.title, kTextColour, layout.title_scale);
  draw_text(image, kPad, layout.y_label_y, plot.y_label, kTextColour);
  draw_text(image, centred((layout.frame.x0 + layout.frame.x1) / 2, text_width(plot.x_label)),
            layout.x_label_y, plot.x_label, kTextColour);
}

}  // namespace

std::string format_bytes(double bytes) {
  constexpr std::array<const char*, 9> kUnits = {"B",  "kB", "MB", "GB", "TB",
                                                 "PB", "EB", "ZB", "YB"};
  size_t unit = 0;
  double scale = 1;
  while (unit + 1 < kUnits.size() && std::fabs(bytes) >= scale * 1000) {
    scale *= 1000;
    ++unit;
  }
  return format_number(bytes / scale) + " " + kUnits[unit];
}

v4d::ImageRgba8 draw_line_plot(const LinePlot& plot) {
  v4d::ImageRgba8 image(plot.width, plot.height);
  fill_rect(image, 0, 0, plot.width, plot.height, kBackground);
  const std::optional<Layout> layout = choose_layout(plot);
  if (!layout) return image;
  draw_grid(image, *layout);
  draw_axes(image, *layout);
  // Data over the axes, so that values at the bottom of the range stay visible.
  for (const Series& series : plot.series) draw_series(image, series, *layout);
  if (!layout->text) return image;
  if (const std::optional<Rect> box = legend_box(plot, *layout)) draw_legend(image, plot, *box);
  draw_labels(image, plot, *layout);
  return image;
}

}  // namespace bench
