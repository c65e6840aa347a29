#include "v4d/phantom.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "v4d/thread_pool.h"

namespace v4d {
namespace {

constexpr double kPi = std::numbers::pi;

// splitmix64: a tiny, well-mixed generator whose output is defined by its code alone, unlike the
// distributions of <random>, which differ between standard libraries.
struct SplitMix64 {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  // Standard normal pair by Box–Muller.
  std::array<double, 2> normal_pair() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    return {r * std::cos(2 * kPi * u2), r * std::sin(2 * kPi * u2)};
  }
};

uint64_t mix_seed(uint64_t a, uint64_t b) {
  SplitMix64 g{a ^ (b * 0xD1B54A32D192ED03ull)};
  return g.next();
}

struct Vec3 {
  double x, y, z;
  Vec3 operator+(Vec3 o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(Vec3 o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  double dot(Vec3 o) const { return x * o.x + y * o.y + z * o.z; }
  Vec3 cross(Vec3 o) const { return {y * o.z - z * o.y, z * o.x - x * o.z, x * o.y - y * o.x}; }
  double norm() const { return std::sqrt(dot(*this)); }
};

double sq(double v) { return v * v; }

// Base of the three phantoms: maps voxels to normalized coordinates in [-1, 1] on each axis,
// asks the kind for noiseless intensities in [0, 1] row by row, adds noise, and quantizes.
class PhantomSequence : public VolumeSequence {
 public:
  explicit PhantomSequence(const PhantomOptions& o) : options_(o) {
    info_.dims = o.dims;
    info_.type = o.type;
    info_.spacing = {1.0, 1.0, 1.0};
    info_.voxel_to_world = scaling_affine(info_.spacing);
    // World origin at the volume centre.
    info_.voxel_to_world[0][3] = -0.5 * (o.dims.x - 1);
    info_.voxel_to_world[1][3] = -0.5 * (o.dims.y - 1);
    info_.voxel_to_world[2][3] = -0.5 * (o.dims.z - 1);
    info_.metadata["phantom.kind"] = phantom_kind_name(o.kind);
    info_.metadata["phantom.seed"] = std::to_string(o.seed);
  }

  const VolumeInfo& info() const override { return info_; }
  uint32_t step_count() const override { return options_.steps; }

  Status read_step(uint32_t t, Volume& out) override {
    V4D_RETURN_ERROR_IF(t >= options_.steps, ErrorCode::kNotFound,
                        "step " + std::to_string(t) + " of " + std::to_string(options_.steps));
    out.reshape(info_.dims, info_.type);
    const Dims d = info_.dims;
    const double full = phantom_full_scale(info_.type);
    ThreadPool& pool = options_.pool ? *options_.pool : default_thread_pool();
    pool.parallel_for(d.z, [&](size_t z) {
      std::vector<float> row(d.x);
      std::vector<uint8_t> inside(d.x);
      for (uint32_t y = 0; y < d.y; ++y) {
        render_row(y, static_cast<uint32_t>(z), t, row.data(), inside.data());
        SplitMix64 rng{mix_seed(mix_seed(options_.seed, t), (uint64_t{z} << 32) | y)};
        add_noise(rng, row.data(), inside.data(), d.x);
        const uint64_t base = (uint64_t{z} * d.y + y) * d.x;
        visit_voxel_type(info_.type, [&](auto tag) {
          using T = decltype(tag);
          T* dst = out.voxels<T>().data() + base;
          for (uint32_t x = 0; x < d.x; ++x) {
            const double v = std::clamp(static_cast<double>(row[x]), 0.0, 1.0);
            if constexpr (std::is_floating_point_v<T>) {
              dst[x] = static_cast<T>(v);
            } else {
              dst[x] = static_cast<T>(std::lround(v * full));
            }
          }
        });
      }
    });
    return ok_status();
  }

 protected:
  // Noiseless intensity in [0, 1] of row (y, z) at step t into row[0..dims.x); inside[x] = 1
  // where noise applies (the body), 0 where the voxel is empty background.
  virtual void render_row(uint32_t y, uint32_t z, uint32_t t, float* row,
                          uint8_t* inside) const = 0;
  // Gaussian noise inside the body; kinds may override (Rician).
  virtual void add_noise(SplitMix64& rng, float* row, const uint8_t* inside, uint32_t n) const {
    const double sigma = noise_sigma();
    if (sigma <= 0) return;
    for (uint32_t x = 0; x < n; x += 2) {
      const auto g = rng.normal_pair();
      if (inside[x]) row[x] += static_cast<float>(sigma * g[0]);
      if (x + 1 < n && inside[x + 1]) row[x + 1] += static_cast<float>(sigma * g[1]);
    }
  }
  virtual double default_noise() const = 0;
  double noise_sigma() const { return options_.noise >= 0 ? options_.noise : default_noise(); }

  // Normalized coordinate of voxel centre i on an axis of n voxels: [-1, 1].
  static double coord(uint32_t i, uint32_t n) { return (2.0 * i + 1.0) / n - 1.0; }

  PhantomOptions options_;
  VolumeInfo info_;
};

// --- vessels ----------------------------------------------------------------------------------

class VesselsPhantom final : public PhantomSequence {
 public:
  explicit VesselsPhantom(const PhantomOptions& o) : PhantomSequence(o) {
    info_.time_step = 1.0;
    grow_tree();
    rasterize_tree();
  }

 private:
  struct Segment {
    Vec3 a, b;
    double radius;
    double start_s;  // path length from the root to a
  };

  double default_noise() const override { return 0.006; }

  // Head: an ellipsoid with a skull shell, brain texture and two ventricles. Outside: 0.
  static double head_radius(double u, double v, double w) {
    return std::sqrt(sq(u / 0.85) + sq(v / 0.9) + sq(w / 0.88));
  }

  void grow_tree() {
    SplitMix64 rng{mix_seed(options_.seed, 0x7EE5)};
    struct Pending { Vec3 start, dir; double length, radius, s; int depth; };
    std::vector<Pending> stack{{{0.0, 0.1, -0.95}, {0.0, -0.1, 1.0}, 0.55, 0.06, 0.0, 0}};
    while (!stack.empty()) {
      Pending p = stack.back();
      stack.pop_back();
      const Vec3 dir = p.dir * (1.0 / p.dir.norm());
      const Vec3 end = p.start + dir * p.length;
      segments_.push_back({p.start, end, p.radius, p.s});
      max_s_ = std::max(max_s_, p.s + p.length);
      if (p.depth == 5) continue;
      // Two children, turned ±(20..40)° about an axis perpendicular to the parent.
      Vec3 helper = std::fabs(dir.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
      Vec3 axis = dir.cross(helper);
      const double spin = 2 * kPi * rng.uniform();
      Vec3 other = dir.cross(axis);
      axis = axis * std::cos(spin) + other * std::sin(spin);
      axis = axis * (1.0 / axis.norm());
      for (int side = 0; side < 2; ++side) {
        const double angle = (side ? -1.0 : 1.0) * (20.0 + 20.0 * rng.uniform()) * kPi / 180.0;
        // Rodrigues rotation of dir about axis.
        const Vec3 rotated = dir * std::cos(angle) + axis.cross(dir) * std::sin(angle) +
                             axis * (axis.dot(dir) * (1 - std::cos(angle)));
        stack.push_back({end, rotated, p.length * (0.68 + 0.1 * rng.uniform()), p.radius * 0.75,
                         p.s + p.length, p.depth + 1});
      }
    }
  }

  // Records, for every voxel inside a vessel, the path distance of the bolus to it.
  void rasterize_tree() {
    const Dims d = info_.dims;
    std::vector<std::pair<uint64_t, float>> hits;
    for (const Segment& seg : segments_) {
      auto to_voxel = [&](double c, uint32_t n) { return (c + 1.0) * n / 2.0 - 0.5; };
      const Vec3 lo{std::min(seg.a.x, seg.b.x) - seg.radius, std::min(seg.a.y, seg.b.y) - seg.radius,
                    std::min(seg.a.z, seg.b.z) - seg.radius};
      const Vec3 hi{std::max(seg.a.x, seg.b.x) + seg.radius, std::max(seg.a.y, seg.b.y) + seg.radius,
                    std::max(seg.a.z, seg.b.z) + seg.radius};
      auto range = [&](double l, double h, uint32_t n) {
        const double a = std::floor(to_voxel(l, n)), b = std::ceil(to_voxel(h, n));
        return std::pair<uint32_t, uint32_t>{
            static_cast<uint32_t>(std::clamp(a, 0.0, double(n))),
            static_cast<uint32_t>(std::clamp(b + 1, 0.0, double(n)))};
      };
      const auto [x0, x1] = range(lo.x, hi.x, d.x);
      const auto [y0, y1] = range(lo.y, hi.y, d.y);
      const auto [z0, z1] = range(lo.z, hi.z, d.z);
      const Vec3 ab = seg.b - seg.a;
      const double len2 = ab.dot(ab), len = std::sqrt(len2);
      for (uint32_t z = z0; z < z1; ++z) {
        for (uint32_t y = y0; y < y1; ++y) {
          for (uint32_t x = x0; x < x1; ++x) {
            const Vec3 p{coord(x, d.x), coord(y, d.y), coord(z, d.z)};
            if (head_radius(p.x, p.y, p.z) >= 0.9) continue;  // vessels stay inside the skull
            const double f = std::clamp((p - seg.a).dot(ab) / len2, 0.0, 1.0);
            const Vec3 q = seg.a + ab * f;
            if ((p - q).norm() <= seg.radius) {
              hits.push_back({(uint64_t{z} * d.y + y) * d.x + x,
                              static_cast<float>(seg.start_s + f * len)});
            }
          }
        }
      }
    }
    // Sort by voxel; where segments overlap keep the earliest arrival.
    std::sort(hits.begin(), hits.end());
    for (const auto& h : hits) {
      if (vessel_.empty() || vessel_.back().first != h.first) vessel_.push_back(h);
    }
  }

  // Gamma-variate-like bolus concentration at path distance s, step t.
  double bolus(double s, uint32_t t) const {
    const double span = max_s_ * 1.3;
    const double front = span * (t + 1.0) / options_.steps;
    const double tau = front - s;
    if (tau <= 0) return 0.0;
    const double tp = 0.35 * max_s_;
    return (tau / tp) * std::exp(1.0 - tau / tp);
  }

  void render_row(uint32_t y, uint32_t z, uint32_t t, float* row, uint8_t* inside) const override {
    const Dims d = info_.dims;
    const double v = coord(y, d.y), w = coord(z, d.z);
    for (uint32_t x = 0; x < d.x; ++x) {
      const double u = coord(x, d.x);
      const double r = head_radius(u, v, w);
      double value = 0.0;
      if (r < 1.0) {
        if (r >= 0.9) {
          value = 0.62;  // skull
        } else if (sq((std::fabs(u) - 0.16) / 0.1) + sq((v + 0.05) / 0.3) + sq(w / 0.2) < 1.0) {
          value = 0.12;  // ventricles
        } else {
          value = 0.30 + 0.04 * std::sin(7 * u) * std::sin(5 * v + 1) * std::sin(6 * w + 2);
        }
      }
      row[x] = static_cast<float>(value);
      inside[x] = r < 1.0;
    }
    // Vessel voxels of this row: a contiguous run of the sorted list.
    const uint64_t first = (uint64_t{z} * d.y + y) * d.x, last = first + d.x;
    auto it = std::lower_bound(vessel_.begin(), vessel_.end(), std::pair<uint64_t, float>{first, -1e30f});
    for (; it != vessel_.end() && it->first < last; ++it) {
      row[it->first - first] = static_cast<float>(0.34 + 0.62 * bolus(it->second, t));
    }
  }

  std::vector<Segment> segments_;
  double max_s_ = 0;
  std::vector<std::pair<uint64_t, float>> vessel_;  // (voxel index, bolus path distance)
};

// --- heart ------------------------------------------------------------------------------------

class HeartPhantom final : public PhantomSequence {
 public:
  explicit HeartPhantom(const PhantomOptions& o) : PhantomSequence(o) {
    info_.time_step = 0.1;
    info_.metadata["phantom.period_steps"] = std::to_string(o.period_steps);
  }

 private:
  double default_noise() const override { return 0.01; }

  void render_row(uint32_t y, uint32_t z, uint32_t t, float* row, uint8_t* inside) const override {
    const Dims d = info_.dims;
    const double v = coord(y, d.y), w = coord(z, d.z);
    // Cardiac phase: the state at t recurs exactly at t + period_steps.
    const double phase = 2 * kPi * (t % options_.period_steps) / options_.period_steps;
    const double scale = 1.0 + 0.15 * std::cos(phase);  // diastole large, systole small
    const double wall = 0.08 / scale;                    // the wall thickens as it contracts
    const Vec3 centre{0.12, -0.12, 0.0};
    const Vec3 semi{0.24 * scale, 0.21 * scale, 0.34 * scale};
    for (uint32_t x = 0; x < d.x; ++x) {
      const double u = coord(x, d.x);
      const double body = sq(u / 0.92) + sq(v / 0.72);
      double value = 0.0;
      if (body < 1.0) {
        value = body > 0.88 ? 0.35 : 0.22;  // skin, then muscle and fat
        if (sq((std::fabs(u) - 0.47) / 0.3) + sq(v / 0.45) + sq(w / 0.85) < 1.0) value = 0.04;  // lungs
        if (sq(u / 0.1) + sq((v - 0.5) / 0.1) < 1.0) value = 0.85;  // spine
        const double lv = sq((u - centre.x) / semi.x) + sq((v - centre.y) / semi.y) +
                          sq((w - centre.z) / semi.z);
        const double outer = sq((u - centre.x) / (semi.x + wall)) +
                             sq((v - centre.y) / (semi.y + wall)) +
                             sq((w - centre.z) / (semi.z + wall));
        if (lv < 1.0) {
          value = 0.75;  // blood pool
        } else if (outer < 1.0) {
          value = 0.42;  // myocardium
        }
      }
      row[x] = static_cast<float>(value);
      inside[x] = body < 1.0;
    }
  }
};

// --- abdomen ----------------------------------------------------------------------------------

class AbdomenPhantom final : public PhantomSequence {
 public:
  explicit AbdomenPhantom(const PhantomOptions& o) : PhantomSequence(o) { info_.time_step = 2.0; }

 private:
  double default_noise() const override { return 0.03; }

  // Rician: the magnitude of a complex signal with Gaussian noise on both channels; the
  // background becomes a Rayleigh noise floor, so nothing is empty.
  void add_noise(SplitMix64& rng, float* row, const uint8_t*, uint32_t n) const override {
    const double sigma = noise_sigma();
    if (sigma <= 0) return;
    for (uint32_t x = 0; x < n; ++x) {
      const auto g = rng.normal_pair();
      row[x] = static_cast<float>(std::hypot(row[x] + sigma * g[0], sigma * g[1]));
    }
  }

  void render_row(uint32_t y, uint32_t z, uint32_t t, float* row, uint8_t* inside) const override {
    const Dims d = info_.dims;
    const double v = coord(y, d.y), w = coord(z, d.z);
    const double breath = 0.12 * std::sin(2 * kPi * t / 5.3);  // non-integer period: no recurrence
    const double drift = 1.0 + 0.04 * std::sin(0.9 * t);
    for (uint32_t x = 0; x < d.x; ++x) {
      const double u = coord(x, d.x);
      const double body = sq(u / 0.92) + sq(v / 0.75);
      double value = 0.0;
      if (body < 1.0) {
        value = 0.25 + 0.08 * std::sin(9 * u + 2.1 * t) * std::sin(8 * v - 1.7 * t) *
                           std::sin(7 * w + 1.3 * t);  // bowel: changes everywhere
        if (sq((u + 0.35) / 0.4) + sq((v + 0.1 - 0.3 * breath) / 0.45) + sq((w - breath) / 0.7) < 1.0)
          value = 0.5;  // liver
        for (double side : {-1.0, 1.0}) {
          if (sq((u - 0.42 * side) / 0.13) + sq((v - 0.35) / 0.16) + sq((w - 0.5 * breath) / 0.3) < 1.0)
            value = 0.65;  // kidneys
        }
        if (sq(u / 0.1) + sq((v - 0.55) / 0.1) < 1.0) value = 0.9;  // spine
        value *= drift;
      }
      row[x] = static_cast<float>(value);
      inside[x] = 1;
    }
  }
};

}  // namespace

const char* phantom_kind_name(PhantomKind kind) {
  switch (kind) {
    case PhantomKind::kVessels: return "vessels";
    case PhantomKind::kHeart: return "heart";
    case PhantomKind::kAbdomen: return "abdomen";
  }
  return "invalid";
}

Result<PhantomKind> parse_phantom_kind(std::string_view name) {
  for (PhantomKind k : {PhantomKind::kVessels, PhantomKind::kHeart, PhantomKind::kAbdomen}) {
    if (name == phantom_kind_name(k)) return k;
  }
  return Status(ErrorCode::kInvalidArgument,
                "unknown phantom '" + std::string(name) + "' (expected vessels, heart or abdomen)");
}

double phantom_full_scale(VoxelType type) {
  switch (type) {
    case VoxelType::kU8: return 255.0;
    case VoxelType::kU16:
    case VoxelType::kI16: return 4095.0;
    case VoxelType::kF32:
    case VoxelType::kF64: return 1.0;
    // Values that need the full width: i32 beyond 16 bits, u32 beyond i32's range.
    case VoxelType::kI32: return 1000000.0;
    case VoxelType::kU32: return 4000000000.0;
  }
  return 1.0;
}

Result<std::unique_ptr<VolumeSequence>> make_phantom(const PhantomOptions& options) {
  VolumeInfo probe;
  probe.dims = options.dims;
  probe.type = options.type;
  V4D_RETURN_IF_ERROR(probe.validate());
  V4D_RETURN_ERROR_IF(options.steps == 0, ErrorCode::kInvalidArgument, "a phantom needs ≥ 1 step");
  V4D_RETURN_ERROR_IF(options.period_steps == 0, ErrorCode::kInvalidArgument,
                      "period_steps must be at least 1");
  V4D_RETURN_ERROR_IF(!std::isfinite(options.noise) || options.noise > 1.0,
                      ErrorCode::kInvalidArgument, "noise must be at most 1 (a fraction of full scale)");
  switch (options.kind) {
    case PhantomKind::kVessels: return std::unique_ptr<VolumeSequence>(new VesselsPhantom(options));
    case PhantomKind::kHeart: return std::unique_ptr<VolumeSequence>(new HeartPhantom(options));
    case PhantomKind::kAbdomen: return std::unique_ptr<VolumeSequence>(new AbdomenPhantom(options));
  }
  return Status(ErrorCode::kInvalidArgument, "unknown phantom kind");
}

}  // namespace v4d
