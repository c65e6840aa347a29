#include "render/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>

#include <nlohmann/json.hpp>

namespace render {
namespace {

using v4d::ErrorCode;
using v4d::Status;

// Piecewise-linear interpolation of component `c` of points (value first), clamped at the ends.
template <size_t N>
double piecewise(const std::vector<std::array<double, N>>& points, double v, size_t c) {
  if (v <= points.front()[0]) return points.front()[c];
  if (v >= points.back()[0]) return points.back()[c];
  auto it = std::upper_bound(points.begin(), points.end(), v,
                             [](double value, const std::array<double, N>& p) { return value < p[0]; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double w = (v - a[0]) / (b[0] - a[0]);
  return a[c] + w * (b[c] - a[c]);
}

template <size_t N>
Status check_points(const std::vector<std::array<double, N>>& points, const char* name, bool required,
                    double component_max) {
  if (points.empty()) {
    if (required) return Status(ErrorCode::kInvalidArgument, std::string("transfer function: '") + name + "' needs at least one point");
    return Status();
  }
  for (size_t i = 0; i < points.size(); ++i) {
    for (size_t c = 0; c < N; ++c) {
      if (!std::isfinite(points[i][c])) {
        return Status(ErrorCode::kInvalidArgument, std::string("transfer function: '") + name + "' point " + std::to_string(i) + " is not finite");
      }
      if (c > 0 && (points[i][c] < 0 || points[i][c] > component_max)) {
        return Status(ErrorCode::kInvalidArgument, std::string("transfer function: '") + name + "' point " + std::to_string(i) +
                                                       " has a component outside [0, 1]");
      }
    }
    if (i > 0 && !(points[i][0] > points[i - 1][0])) {
      return Status(ErrorCode::kInvalidArgument, std::string("transfer function: '") + name + "' values must increase strictly (point " +
                                                     std::to_string(i) + ")");
    }
  }
  return Status();
}

template <size_t N>
v4d::Result<std::vector<std::array<double, N>>> points_from_json(const nlohmann::json& j, const char* name) {
  if (!j.is_array()) return Status(ErrorCode::kInvalidArgument, std::string("transfer function: '") + name + "' must be an array");
  std::vector<std::array<double, N>> out;
  for (const auto& p : j) {
    if (!p.is_array() || p.size() != N) {
      return Status(ErrorCode::kInvalidArgument, std::string("transfer function: each '") + name + "' point has " + std::to_string(N) + " numbers");
    }
    std::array<double, N> a{};
    for (size_t c = 0; c < N; ++c) {
      if (!p[c].is_number()) return Status(ErrorCode::kInvalidArgument, std::string("transfer function: '") + name + "' holds a non-number");
      a[c] = p[c].get<double>();
    }
    out.push_back(a);
  }
  return out;
}

v4d::Result<double> number(const nlohmann::json& j, const char* name) {
  if (!j.is_number()) return Status(ErrorCode::kInvalidArgument, std::string("transfer function: '") + name + "' must be a number");
  return j.get<double>();
}

}  // namespace

Status TransferFunction::validate() const {
  V4D_RETURN_IF_ERROR(check_points(colour, "colour", true, 1.0));
  V4D_RETURN_IF_ERROR(check_points(opacity, "opacity", true, 1.0));
  V4D_RETURN_IF_ERROR(check_points(gradient_opacity, "gradient_opacity", false, 1.0));
  if (!gradient_opacity.empty() && gradient_opacity.front()[0] < 0) {
    return Status(ErrorCode::kInvalidArgument, "transfer function: 'gradient_opacity' magnitudes must be ≥ 0");
  }
  if (unit_distance && !(std::isfinite(*unit_distance) && *unit_distance > 0)) {
    return Status(ErrorCode::kInvalidArgument, "transfer function: 'unit_distance' must be finite and > 0");
  }
  if (window && !(std::isfinite((*window)[0]) && std::isfinite((*window)[1]) && (*window)[0] < (*window)[1])) {
    return Status(ErrorCode::kInvalidArgument, "transfer function: 'window' must be [lo, hi] with lo < hi");
  }
  for (double k : {shading.ambient, shading.diffuse, shading.specular}) {
    if (!(std::isfinite(k) && k >= 0)) return Status(ErrorCode::kInvalidArgument, "transfer function: shading coefficients must be finite and ≥ 0");
  }
  if (!(std::isfinite(shading.shininess) && shading.shininess >= 1)) {
    return Status(ErrorCode::kInvalidArgument, "transfer function: 'shininess' must be finite and ≥ 1");
  }
  return Status();
}

std::array<double, 3> TransferFunction::colour_at(double value) const {
  return {piecewise(colour, value, 1), piecewise(colour, value, 2), piecewise(colour, value, 3)};
}
double TransferFunction::opacity_at(double value) const { return piecewise(opacity, value, 1); }
double TransferFunction::gradient_factor_at(double magnitude) const {
  return gradient_opacity.empty() ? 1.0 : piecewise(gradient_opacity, magnitude, 1);
}
std::array<double, 2> TransferFunction::mip_window() const {
  if (window) return *window;
  double lo = opacity.front()[0], hi = opacity.back()[0];
  if (!(hi > lo)) hi = lo + 1;
  return {lo, hi};
}
std::array<double, 2> TransferFunction::value_span() const {
  return {std::min(colour.front()[0], opacity.front()[0]), std::max(colour.back()[0], opacity.back()[0])};
}

v4d::Result<TransferFunction> parse_transfer_function(std::string_view json_text) {
  nlohmann::json j = nlohmann::json::parse(json_text.begin(), json_text.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status(ErrorCode::kInvalidArgument, "transfer function: not valid JSON");
  if (!j.is_object()) return Status(ErrorCode::kInvalidArgument, "transfer function: must be a JSON object");
  TransferFunction tf;
  for (const auto& [key, value] : j.items()) {
    if (key == "colour" || key == "color") {
      V4D_ASSIGN_OR_RETURN(tf.colour, points_from_json<4>(value, "colour"));
    } else if (key == "opacity") {
      V4D_ASSIGN_OR_RETURN(tf.opacity, points_from_json<2>(value, "opacity"));
    } else if (key == "gradient_opacity") {
      V4D_ASSIGN_OR_RETURN(tf.gradient_opacity, points_from_json<2>(value, "gradient_opacity"));
    } else if (key == "unit_distance") {
      V4D_ASSIGN_OR_RETURN(tf.unit_distance, number(value, "unit_distance"));
    } else if (key == "window") {
      if (!value.is_array() || value.size() != 2) return Status(ErrorCode::kInvalidArgument, "transfer function: 'window' must be [lo, hi]");
      std::array<double, 2> w{};
      V4D_ASSIGN_OR_RETURN(w[0], number(value[0], "window"));
      V4D_ASSIGN_OR_RETURN(w[1], number(value[1], "window"));
      tf.window = w;
    } else if (key == "shading") {
      if (value.is_boolean()) {
        tf.shading.enabled = value.get<bool>();
        continue;
      }
      if (!value.is_object()) return Status(ErrorCode::kInvalidArgument, "transfer function: 'shading' must be an object or false");
      for (const auto& [skey, svalue] : value.items()) {
        double* target = skey == "ambient" ? &tf.shading.ambient
                         : skey == "diffuse" ? &tf.shading.diffuse
                         : skey == "specular" ? &tf.shading.specular
                         : skey == "shininess" ? &tf.shading.shininess
                                               : nullptr;
        if (!target) return Status(ErrorCode::kInvalidArgument, "transfer function: unknown shading key '" + skey + "'");
        V4D_ASSIGN_OR_RETURN(*target, number(svalue, skey.c_str()));
      }
    } else {
      return Status(ErrorCode::kInvalidArgument, "transfer function: unknown key '" + key + "'");
    }
  }
  V4D_RETURN_IF_ERROR(tf.validate());
  return tf;
}

v4d::Result<TransferFunction> read_transfer_function(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(ErrorCode::kIoError, "cannot open transfer function " + path.string());
  std::ostringstream text;
  text << in.rdbuf();
  auto tf = parse_transfer_function(text.str());
  if (!tf.ok()) return tf.status().with_context(path.string());
  return tf;
}

std::string to_json(const TransferFunction& tf) {
  nlohmann::ordered_json j;
  j["colour"] = tf.colour;
  j["opacity"] = tf.opacity;
  if (!tf.gradient_opacity.empty()) j["gradient_opacity"] = tf.gradient_opacity;
  if (tf.unit_distance) j["unit_distance"] = *tf.unit_distance;
  if (tf.window) j["window"] = *tf.window;
  if (tf.shading.enabled) {
    j["shading"] = {{"ambient", tf.shading.ambient}, {"diffuse", tf.shading.diffuse},
                    {"specular", tf.shading.specular}, {"shininess", tf.shading.shininess}};
  } else {
    j["shading"] = false;
  }
  return j.dump(2) + "\n";
}

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {"grey", "ct-bone", "mri-soft", "vessels"};
  return names;
}

v4d::Result<TransferFunction> preset_transfer_function(std::string_view name, double lo, double hi) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi)) {
    return Status(ErrorCode::kInvalidArgument, "transfer function preset: the data range must be lo < hi");
  }
  auto at = [&](double f) { return lo + f * (hi - lo); };
  TransferFunction tf;
  if (name == "grey") {
    tf.colour = {{at(0), 0, 0, 0}, {at(1), 1, 1, 1}};
    tf.opacity = {{at(0), 0}, {at(1), 0.5}};
  } else if (name == "ct-bone") {
    tf.colour = {{at(0), 0, 0, 0}, {at(0.3), 0.55, 0.25, 0.15}, {at(0.6), 0.9, 0.8, 0.7}, {at(1), 1, 1, 0.95}};
    tf.opacity = {{at(0), 0}, {at(0.25), 0}, {at(0.35), 0.05}, {at(0.55), 0.1}, {at(0.7), 0.8}, {at(1), 0.95}};
  } else if (name == "mri-soft") {
    tf.colour = {{at(0), 0, 0, 0}, {at(0.25), 0.6, 0.1, 0.05}, {at(0.6), 1, 0.6, 0.2}, {at(1), 1, 1, 0.8}};
    tf.opacity = {{at(0), 0}, {at(0.1), 0}, {at(0.3), 0.03}, {at(0.7), 0.3}, {at(1), 0.6}};
  } else if (name == "vessels") {
    // Made for contrast-filled vessels brighter than bone (the vessels phantom, CT angiography):
    // soft tissue clear, bone a faint veil, the brightest structures opaque.
    tf.colour = {{at(0), 0.3, 0.1, 0.1}, {at(0.6), 0.85, 0.8, 0.7}, {at(0.78), 0.9, 0.2, 0.15}, {at(1), 1, 0.9, 0.6}};
    tf.opacity = {{at(0), 0}, {at(0.55), 0}, {at(0.64), 0.015}, {at(0.72), 0.015}, {at(0.85), 0.6}, {at(1), 0.9}};
  } else {
    return Status(ErrorCode::kInvalidArgument, "unknown transfer function preset '" + std::string(name) + "'");
  }
  tf.window = std::array<double, 2>{lo, hi};
  return tf;
}

std::array<double, 2> percentile_window(const v4d::Volume& volume, double low_fraction, double high_fraction) {
  return v4d::visit_voxel_type(volume.type(), [&](auto tag) -> std::array<double, 2> {
    using T = decltype(tag);
    const auto voxels = volume.voxels<T>();
    double min = std::numeric_limits<double>::infinity(), max = -min;
    uint64_t n = 0;
    for (T v : voxels) {
      const double d = static_cast<double>(v);
      if (!std::isfinite(d)) continue;
      min = std::min(min, d), max = std::max(max, d);
      ++n;
    }
    if (n == 0) return {0, 1};
    if (!(max > min)) return {min, min + 1};
    // A histogram rather than a sort: two passes and 512 KiB whatever the volume's size. Integer
    // voxels spanning fewer values than bins get one bin per value, so the percentiles are exact.
    constexpr size_t kBins = 65536;
    const bool exact = std::is_integral_v<T> && max - min < double(kBins);
    const double width = exact ? 1.0 : (max - min) / double(kBins);
    std::vector<uint64_t> histogram(kBins);
    for (T v : voxels) {
      const double d = static_cast<double>(v);
      if (!std::isfinite(d)) continue;
      histogram[std::min(kBins - 1, static_cast<size_t>((d - min) / width))]++;
    }
    // The value of rank floor(f·(n − 1)) in ascending order: the lower edge of its bin when exact,
    // else the bin's middle.
    auto value_at = [&](double f) {
      const uint64_t rank = static_cast<uint64_t>(std::clamp(f, 0.0, 1.0) * double(n - 1));
      uint64_t below = 0;
      size_t bin = 0;
      while (below + histogram[bin] <= rank) below += histogram[bin++];
      return exact ? min + double(bin) : std::min(max, min + (double(bin) + 0.5) * width);
    };
    const double lo = value_at(low_fraction);
    double hi = value_at(high_fraction);
    if (!(hi > lo)) hi = max > lo ? max : lo + 1;
    return {lo, hi};
  });
}

v4d::Result<TransferFunction> window_transfer_function(double lo, double hi) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi)) {
    return Status(ErrorCode::kInvalidArgument, "transfer function window: need lo < hi");
  }
  auto at = [&](double f) { return lo + f * (hi - lo); };
  TransferFunction tf;
  // Values below the window (background, air) clear; the window's first 5 % too, so that the
  // noise of a background at the 1st percentile does not veil the volume.
  tf.colour = {{at(0), 0.35, 0.2, 0.1}, {at(0.5), 0.85, 0.65, 0.45}, {at(1), 1, 0.97, 0.9}};
  tf.opacity = {{at(0), 0}, {at(0.05), 0}, {at(1), 0.3}};
  tf.window = std::array<double, 2>{lo, hi};
  return tf;
}

v4d::Result<TransferFunction> fitted_transfer_function(const v4d::Volume& volume) {
  const auto window = percentile_window(volume);
  return window_transfer_function(window[0], window[1]);
}

}  // namespace render
