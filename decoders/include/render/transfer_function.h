// Transfer functions (spec/rendering.md §4): piecewise-linear colour and opacity of the sample
// value, an optional gradient-magnitude opacity factor, the opacity's unit distance, the MIP
// window and the shading coefficients. Read from and written to JSON; presets over a data range.
#ifndef RENDER_TRANSFER_FUNCTION_H_
#define RENDER_TRANSFER_FUNCTION_H_

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "v4d/status.h"
#include "v4d/volume.h"

namespace render {

struct Shading {
  bool enabled = true;
  double ambient = 0.3, diffuse = 0.7, specular = 0.3, shininess = 20;
  friend bool operator==(const Shading&, const Shading&) = default;
};

struct TransferFunction {
  std::vector<std::array<double, 4>> colour;            // (value, r, g, b), values increasing
  std::vector<std::array<double, 2>> opacity;           // (value, a)
  std::vector<std::array<double, 2>> gradient_opacity;  // (|∇f| world, factor); empty = none
  std::optional<double> unit_distance;                  // world units; default: smallest spacing
  std::optional<std::array<double, 2>> window;          // MIP grey window; default: opacity's ends
  Shading shading;

  // Control points strictly increasing, components in [0, 1], finite numbers, ≥ 1 point each.
  v4d::Status validate() const;
  // The piecewise-linear functions, clamped outside their control points.
  std::array<double, 3> colour_at(double value) const;
  double opacity_at(double value) const;
  double gradient_factor_at(double magnitude) const;  // 1 when there is no gradient opacity
  std::array<double, 2> mip_window() const;
  // The values the TF's control points span (colour and opacity together).
  std::array<double, 2> value_span() const;
  friend bool operator==(const TransferFunction&, const TransferFunction&) = default;
};

v4d::Result<TransferFunction> parse_transfer_function(std::string_view json_text);
v4d::Result<TransferFunction> read_transfer_function(const std::filesystem::path& path);
std::string to_json(const TransferFunction& tf);  // parse_transfer_function(to_json(tf)) == tf

// Presets over the data range [lo, hi] (lo < hi): "grey" (linear ramp), "ct-bone" (soft tissue
// faint, bone opaque), "mri-soft" (mid intensities, red-yellow), "vessels" (bright structures
// opaque, the rest clear).
v4d::Result<TransferFunction> preset_transfer_function(std::string_view name, double lo, double hi);
const std::vector<std::string>& preset_names();

// The default transfer function, "auto" (`v4d render` without --tf): fitted to the data, so that
// a volume whose values sit anywhere in its type's range renders visibly. percentile_window gives
// the values at the low and high fractions of the volume's value histogram (default its 1st and
// 99th percentiles; NaN and ±Inf left out; exact for integer voxels spanning under 65536 values,
// else within 1/65536 of the range); when they coincide, hi is the largest value (or lo + 1 for a
// constant volume), so that lo < hi always. window_transfer_function(lo, hi) is the TF over that
// window: opacity 0 up to lo + 5 % of the window, rising linearly to 0.3 at hi and beyond, colour
// from dark brown through tan to warm white; MIP window [lo, hi]. fitted_transfer_function is
// the two together.
std::array<double, 2> percentile_window(const v4d::Volume& volume, double low_fraction = 0.01,
                                        double high_fraction = 0.99);
v4d::Result<TransferFunction> window_transfer_function(double lo, double hi);
v4d::Result<TransferFunction> fitted_transfer_function(const v4d::Volume& volume);

}  // namespace render

#endif  // RENDER_TRANSFER_FUNCTION_H_
