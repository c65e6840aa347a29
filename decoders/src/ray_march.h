// The per-ray kernel of the ray-caster: marches the samples n0..n1 of one ray through the volume
// (spec/rendering.md §3–6), skipping min–max cells that are transparent and compositing cells of
// one value in closed form. Every code path that takes a sample goes through here, so block-wise
// and monolithic rendering evaluate bit-identical samples.
#ifndef RENDER_SRC_RAY_MARCH_H_
#define RENDER_SRC_RAY_MARCH_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "cell_grid.h"
#include "cell_groups.h"
#include "gradient_volume.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "tf_table.h"

namespace render::internal {

// What one render needs, fixed for the whole image.
struct MarchContext {
  const void* voxels = nullptr;
  const Float4* gradients = nullptr;  // when shade or gradient_opacity: value, world gradient
  v4d::Dims dims;
  int64_t stride_y = 0, stride_z = 0;
  const CellGrid* cells = nullptr;
  const std::vector<uint8_t>* cell_class = nullptr;  // composite mode, per cell
  const std::vector<float>* cell_value = nullptr;    // the value of each constant cell
  const CellGroups* groups = nullptr;                // composite mode: runs over groups of cells
  const TfTable* table = nullptr;
  const TransferFunction* tf = nullptr;
  bool shade = false, gradient_opacity = false;
  bool wide_vectors = false;  // the packet kernel may use AVX2 (packet_march.h): the CPU has it
  float ambient = 0, diffuse = 0, specular = 0;
  float flat_epsilon = 0;
  // x^shininess at x = i / kSpecularIntervals, i = 0..kSpecularIntervals, as pairs (load_pairs):
  // 2 · kSpecularIntervals floats.
  static constexpr int32_t kSpecularIntervals = 1024;
  const float* specular_pairs = nullptr;
};

// A partial pixel: premultiplied colour and opacity (composite), or the maximum (MIP, in r).
struct Partial {
  float r = 0, g = 0, b = 0, a = 0;
};
inline Partial empty_partial(RenderMode mode) {
  return mode == RenderMode::kMip ? Partial{-std::numeric_limits<float>::infinity(), 0, 0, 0} : Partial{};
}

struct MarchCounters {
  uint64_t samples = 0, shaded = 0, closed_form_runs = 0;
};
inline MarchCounters& operator+=(MarchCounters& to, const MarchCounters& c) {
  to.samples += c.samples, to.shaded += c.shaded, to.closed_form_runs += c.closed_form_runs;
  return to;
}

// Voxel index along an axis that owns coordinate p (spec §1), as an integer.
inline int32_t owner(float p) { return static_cast<int32_t>(std::floor(p + 0.5f)); }

// floor(max(t, n)) + 1: the first sample past ray parameter t, and at least the one after n.
// By truncation: std::floor is a libm call in the baseline x86-64 build (no SSE4.1 round), and
// this runs at every stop of a run and every face a block walk crosses.
inline int64_t first_sample_past(double t, int32_t n) {
  const double c = std::max(t, double(n));
  int64_t m = static_cast<int64_t>(c);
  if (double(m) > c) --m;
  return m + 1;
}

// The first sample after n (at most limit + 1) that lies beyond the box of owning voxels
// [lo, hi] per axis, for a ray at sample n inside it: where the ray crosses the box's far faces,
// computed in floating point. A sample within rounding distance of a face may be counted on
// either side; the cell grid and the dirty regions allow for that (kAttributionSlack).
inline int32_t run_end(const RayGeometry::Ray& ray, int32_t n, const int32_t lo[3], const int32_t hi[3], int32_t limit) {
  double t = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double s = ray.step[a];
    if (s > 0) t = std::min(t, (hi[a] + 0.5 - double(ray.origin[a])) / s);
    else if (s < 0) t = std::min(t, (lo[a] - 0.5 - double(ray.origin[a])) / s);
  }
  if (!(t < double(limit))) return limit + 1;
  return static_cast<int32_t>(std::min<int64_t>(first_sample_past(t, n), int64_t{limit} + 1));
}

template <class T>
class Marcher {
 public:
  explicit Marcher(const MarchContext& ctx) : c_(ctx), v_(static_cast<const T*>(ctx.voxels)) {
    const uint32_t d[3] = {ctx.dims.x, ctx.dims.y, ctx.dims.z};
    const int64_t stride[3] = {1, ctx.stride_y, ctx.stride_z};
    for (int a = 0; a < 3; ++a) {
      top_[a] = static_cast<float>(d[a] - 1);
      last_cell_[a] = d[a] >= 2 ? static_cast<int32_t>(d[a] - 2) : 0;
      stride_[a] = stride[a];
    }
    sx_ = d[0] >= 2 ? 1 : 0;
    sy_ = d[1] >= 2 ? ctx.stride_y : 0;
    sz_ = d[2] >= 2 ? ctx.stride_z : 0;
  }

  // Composites samples n0..n1 of `ray` into `acc`; stops once acc.a ≥ ert. Returns whether it
  // stopped early.
  bool composite(const RayGeometry::Ray& ray, int32_t n0, int32_t n1, Partial& acc, float ert, MarchCounters& count) const {
    // Counted locally and added once: callers keep one counter per tile, side by side, and two
    // threads incrementing neighbouring counters every sample would share a cache line (which
    // cost 45 % of the regular ray-caster's frame time). The partial stays local the same way.
    MarchCounters local;
    Partial sum = acc;
    const bool stopped = composite_counted(ray, n0, n1, sum, ert, local);
    acc = sum;
    count += local;
    return stopped;
  }

  // The maximum of samples n0..n1 into acc.r (MIP).
  void maximum(const RayGeometry::Ray& ray, int32_t n0, int32_t n1, Partial& acc, MarchCounters& count) const {
    MarchCounters local;
    Partial max = acc;
    maximum_counted(ray, n0, n1, max, local);
    acc = max;
    count += local;
  }

 private:
  template <class U>
  friend class PacketMarcher;

  [[gnu::always_inline]] bool composite_counted(const RayGeometry::Ray& ray, int32_t n0, int32_t n1, Partial& acc, float ert, MarchCounters& count) const {
    int32_t n = n0;
    while (n <= n1) {
      const Run run = run_at(ray, n, n1);
      const uint8_t k = run.kind;
      const int32_t end = run.end;
      if (k == kTransparentCell) {
        n = end;
        continue;
      }
      if (k == kConstantCell) {
        closed_form(ray, (*c_.cell_value)[run.cell], end - n, acc);
        ++count.closed_form_runs;
        if (acc.a >= ert) return true;
        n = end;
        continue;
      }
      // The next sample's corners are found (and fetched) while this one is composited.
      Corner here = corner_of(RayGeometry::sample_point(ray, n));
      for (; n < end; ++n) {
        ++count.samples;
        const Corner next = corner_of(RayGeometry::sample_point(ray, n + 1));
        if (c_.gradients) prefetch(next.at);
        if (sample(ray, here, acc, count) && acc.a >= ert) return true;
        here = next;
      }
    }
    return false;
  }

  [[gnu::always_inline]] void maximum_counted(const RayGeometry::Ray& ray, int32_t n0, int32_t n1, Partial& acc, MarchCounters& count) const {
    const auto& grid = *c_.cells;
    int32_t n = n0;
    while (n <= n1) {
      int32_t o[3];
      const uint64_t cell = cell_of(ray, n, o);
      const float cell_max = grid.max(cell);
      const int32_t end = cell_run_end(ray, n, o, n1);
      // Every sample of a cell is at most its max, and exactly it when the cell is constant.
      if (cell_max <= acc.r || grid.min(cell) == cell_max) {
        if (cell_max > acc.r) acc.r = cell_max;
        n = end;
        continue;
      }
      count.samples += end - n;
      for (; n < end; ++n) {
        const Corner c = corner_of(RayGeometry::sample_point(ray, n));
        const float value = trilinear(c.at, c.f);
        if (value > acc.r) acc.r = value;
      }
    }
  }

 public:  // the pieces a fused marcher (fused_march.h) shares
  const MarchContext& context() const { return c_; }
  // A sample's cost is mostly waiting for its corners: fetch them a sample ahead.
  void prefetch(int64_t at) const {
    const Float4* g = c_.gradients + at;
    __builtin_prefetch(g);
    __builtin_prefetch(g + sy_);
    __builtin_prefetch(g + sz_);
    __builtin_prefetch(g + sy_ + sz_);
  }

  // The min–max cell of sample n, and its owning voxel in o.
  uint64_t cell_of(const RayGeometry::Ray& ray, int32_t n, int32_t o[3]) const {
    owners(RayGeometry::sample_point(ray, n), o);
    return c_.cells->index(o[0] >> kCellShift, o[1] >> kCellShift, o[2] >> kCellShift);
  }

  void owners(const std::array<float, 3>& p, int32_t o[3]) const {
    const int32_t d[3] = {int32_t(c_.dims.x), int32_t(c_.dims.y), int32_t(c_.dims.z)};
    for (int a = 0; a < 3; ++a) o[a] = std::clamp(owner(p[a]), 0, d[a] - 1);
  }

  int32_t cell_run_end(const RayGeometry::Ray& ray, int32_t n, const int32_t o[3], int32_t n1) const {
    return box_run_end(ray, n, o, kCellShift, n1);
  }
  // The end of the run from sample n (owned by voxel o) through the aligned box of 2^shift voxels
  // per side around o, at most n1 + 1.
  static int32_t box_run_end(const RayGeometry::Ray& ray, int32_t n, const int32_t o[3], uint32_t shift, int32_t n1) {
    int32_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = (o[a] >> shift) << shift;
      hi[a] = lo[a] + (int32_t{1} << shift) - 1;
    }
    return run_end(ray, n, lo, hi, n1);
  }

  // The run of samples from n to at most n1 that one class covers, composite mode: through the
  // largest group of cells around sample n's owner whose cells all take (or all skip) their
  // samples (cell_groups.h), else through its cell. `cell` is the cell's index (for a constant
  // cell's value); a group's run has none.
  struct Run {
    int32_t end;
    uint8_t kind;
    uint64_t cell;
  };
  [[gnu::always_inline]] Run run_at(const RayGeometry::Ray& ray, int32_t n, int32_t n1) const {
    int32_t o[3];
    owners(RayGeometry::sample_point(ray, n), o);
    if (c_.groups) {
      for (int level = CellGroups::kLevels; level >= 1; --level) {
        const uint8_t kind = c_.groups->kind(level, o);
        if (kind != kMixedGroup) return {box_run_end(ray, n, o, kCellShift + uint32_t(level), n1), kind, 0};
      }
    }
    const uint64_t cell = c_.cells->index(o[0] >> kCellShift, o[1] >> kCellShift, o[2] >> kCellShift);
    return {box_run_end(ray, n, o, kCellShift, n1), (*c_.cell_class)[cell], cell};
  }

  // The interpolation cell of a point: the linear index of its low corner and the fractions.
  struct Corner {
    int64_t at;
    float f[3];
  };
  // Point p clamped to [0, d − 1] per axis (spec §3). Steps to the other corners are sx_, sy_,
  // sz_ (0 along an axis of one voxel).
  [[gnu::always_inline]] Corner corner_of(const std::array<float, 3>& p) const {
    Corner c;
    const float qx = std::min(std::max(p[0], 0.0f), top_[0]);  // also maps NaN to 0
    const float qy = std::min(std::max(p[1], 0.0f), top_[1]);
    const float qz = std::min(std::max(p[2], 0.0f), top_[2]);
    const int32_t ix = std::min(static_cast<int32_t>(qx), last_cell_[0]);  // q ≥ 0: truncation is floor
    const int32_t iy = std::min(static_cast<int32_t>(qy), last_cell_[1]);
    const int32_t iz = std::min(static_cast<int32_t>(qz), last_cell_[2]);
    c.f[0] = qx - static_cast<float>(ix);
    c.f[1] = qy - static_cast<float>(iy);
    c.f[2] = qz - static_cast<float>(iz);
    c.at = ix + int64_t{iy} * stride_[1] + int64_t{iz} * stride_[2];
    return c;
  }

  static float lerp(float a, float b, float w) { return a + w * (b - a); }

  // Trilinear interpolation of corners v_zyx, as a chain of lerps along x, then y, then z (so
  // equal corners give exactly their value).
  [[gnu::always_inline]] static float trilinear8(float v000, float v001, float v010, float v011, float v100, float v101, float v110,
                                                 float v111, const float f[3]) {
    const float c00 = lerp(v000, v001, f[0]);
    const float c10 = lerp(v010, v011, f[0]);
    const float c01 = lerp(v100, v101, f[0]);
    const float c11 = lerp(v110, v111, f[0]);
    return lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2]);
  }
  float trilinear(int64_t o, const float f[3]) const {
    const T* v = v_ + o;
    return trilinear8(float(v[0]), float(v[sx_]), float(v[sy_]), float(v[sy_ + sx_]), float(v[sz_]), float(v[sz_ + sx_]),
                      float(v[sz_ + sy_]), float(v[sz_ + sy_ + sx_]), f);
  }

  // Takes the sample whose cell is c; returns whether it added anything.
  bool sample(const RayGeometry::Ray& ray, const Corner& c, Partial& acc, MarchCounters& count) const {
    float rgb[3], alpha, value;
    if (!evaluate(ray, c, rgb, alpha, value, count)) return false;
    const float w = (1.0f - acc.a) * alpha;
    acc.r += w * rgb[0];
    acc.g += w * rgb[1];
    acc.b += w * rgb[2];
    acc.a += w;
    return true;
  }

  // Classifies and shades the sample whose cell is c (spec §5): its value, colour S and corrected
  // opacity α; false when α = 0. Values and gradients come from the gradient volume when the
  // context has one, otherwise values from the voxels.
  bool evaluate(const RayGeometry::Ray& ray, const Corner& c, float rgb[3], float& alpha, float& value, MarchCounters& count) const {
    const float* f = c.f;
    const int64_t o = c.at;
    float gx = 0, gy = 0, gz = 0;
    if (c_.gradients) {
      // Value and gradient together from the cell's corners (gradient_volume.h).
      const Float4* g = c_.gradients;
      const Float4 c00 = lerp4(g[o], g[o + sx_], f[0]);
      const Float4 c10 = lerp4(g[o + sy_], g[o + sy_ + sx_], f[0]);
      const Float4 c01 = lerp4(g[o + sz_], g[o + sz_ + sx_], f[0]);
      const Float4 c11 = lerp4(g[o + sz_ + sy_], g[o + sz_ + sy_ + sx_], f[0]);
      const Float4 r = lerp4(lerp4(c00, c10, f[1]), lerp4(c01, c11, f[1]), f[2]);
      value = r[0], gx = r[1], gy = r[2], gz = r[3];
    } else {
      value = trilinear(o, f);
    }
    const TfTable::Entry e = c_.table->at(value);
    if (!(e.raw > 0.0f)) return false;
    alpha = e.rgba[3];
    rgb[0] = e.rgba[0], rgb[1] = e.rgba[1], rgb[2] = e.rgba[2];
    if (c_.shade || c_.gradient_opacity) {
      ++count.shaded;
      const float magnitude = std::sqrt(gx * gx + gy * gy + gz * gz);  // world space (gradient_volume.h)
      if (c_.gradient_opacity) {
        const float raw = e.raw * static_cast<float>(c_.tf->gradient_factor_at(magnitude));
        if (!(raw > 0.0f)) return false;
        alpha = c_.table->correct(raw);
      }
      if (c_.shade) shade(ray, gx, gy, gz, magnitude, rgb[0], rgb[1], rgb[2]);
    }
    return true;
  }

  void shade(const RayGeometry::Ray& ray, float wx, float wy, float wz, float magnitude, float& r, float& g, float& b) const {
    float k = c_.ambient + c_.diffuse, s = 0;
    if (magnitude > c_.flat_epsilon) {
      const float ndl = std::min(1.0f, std::abs(wx * ray.light[0] + wy * ray.light[1] + wz * ray.light[2]) / magnitude);
      k = c_.ambient + c_.diffuse * ndl;
      const float u = ndl * static_cast<float>(MarchContext::kSpecularIntervals);
      const int32_t i = std::min(static_cast<int32_t>(u), MarchContext::kSpecularIntervals - 1);
      const float* pair = c_.specular_pairs + 2 * i;
      s = c_.specular * lerp(pair[0], pair[1], u - static_cast<float>(i));
    }
    r = r * k + s;
    g = g * k + s;
    b = b * k + s;
  }

  // n samples of one value, zero gradient: thesis eq. 3.5, 3.6.
  void closed_form(const RayGeometry::Ray& ray, float value, int32_t n, Partial& acc) const {
    const TfTable::Entry e = c_.table->at(value);
    if (!(e.raw > 0.0f) || n <= 0) return;
    float alpha = e.rgba[3];
    float sr = e.rgba[0], sg = e.rgba[1], sb = e.rgba[2];
    if (c_.gradient_opacity) {
      const float raw = e.raw * static_cast<float>(c_.tf->gradient_factor_at(0.0));
      if (!(raw > 0.0f)) return;
      alpha = c_.table->correct(raw);
    }
    if (c_.shade) shade(ray, 0, 0, 0, 0, sr, sg, sb);
    const float run_alpha = static_cast<float>(1.0 - std::pow(1.0 - double(alpha), double(n)));
    const float w = (1.0f - acc.a) * run_alpha;
    acc.r += w * sr;
    acc.g += w * sg;
    acc.b += w * sb;
    acc.a += w;
  }

  const MarchContext& c_;
  const T* v_;
  float top_[3];
  int32_t last_cell_[3];
  int64_t stride_[3];
  int64_t sx_, sy_, sz_;
};

}  // namespace render::internal

#endif  // RENDER_SRC_RAY_MARCH_H_
