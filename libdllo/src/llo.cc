#include "dllo/llo.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <string>
#include <type_traits>

namespace dllo {
namespace {

using v4d::ErrorCode;

// What a subtree looks like to its parent: homogeneous (a candidate leaf) or not, with the
// statistics of its input voxels (eq. 3.4 combines them without revisiting voxels).
template <class T>
struct Summary {
  bool homogeneous = false;
  T value{};
  double sum = 0, sum_sq = 0;
  uint64_t n = 0;
  T lo{}, hi{};
  bool same_bits = true;  // every voxel has the bit pattern of `first`
  bool any_nan = false;
  bool any_infinite = false;
  T first{};
};

template <class T>
bool same_bits(T a, T b) {
  if constexpr (std::is_same_v<T, float>) {
    return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b);
  } else if constexpr (std::is_same_v<T, double>) {
    return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
  } else {
    return a == b;
  }
}

template <class T>
class RootBuilder {
 public:
  RootBuilder(const v4d::Volume& volume, const Forest& forest, const BuildOptions& options, uint32_t root,
              std::vector<Leaf>& out)
      : volume_(volume), forest_(forest), options_(options), root_(root), out_(out),
        background_(static_cast<T>(options.background)) {}

  void run() {
    Summary<T> s = visit({root_, 0, 0, 0, 0});
    if (s.homogeneous) emit(OctantKey{root_, 0, 0, 0, 0}, s);
  }

 private:
  Summary<T> visit(const OctantKey& key) {
    if (key.depth == forest_.max_depth()) return scan(key);
    Summary<T> merged;
    bool all_homogeneous = true;
    Summary<T> children[8];
    bool present[8] = {};
    for (uint32_t i = 0; i < 8; ++i) {
      const OctantKey c = child_of(key, i);
      if (!forest_.contains(c)) continue;
      present[i] = true;
      children[i] = visit(c);
      all_homogeneous = all_homogeneous && children[i].homogeneous;
      combine(merged, children[i]);
    }
    if (all_homogeneous && decide(merged)) return merged;
    for (uint32_t i = 0; i < 8; ++i) {
      if (present[i] && children[i].homogeneous) emit(child_of(key, i), children[i]);
    }
    merged.homogeneous = false;
    return merged;
  }

  // A node at the minimum leaf size: its voxels, read once.
  Summary<T> scan(const OctantKey& key) {
    const Box b = forest_.box(key);
    const v4d::Dims d = volume_.dims();
    auto all = volume_.voxels<T>();
    Summary<T> s;
    s.first = all[(uint64_t{b.origin.z} * d.y + b.origin.y) * d.x + b.origin.x];
    s.lo = s.hi = s.first;
    for (uint32_t z = 0; z < b.extent.z; ++z) {
      for (uint32_t y = 0; y < b.extent.y; ++y) {
        const T* row = all.data() + (uint64_t{b.origin.z + z} * d.y + (b.origin.y + y)) * d.x + b.origin.x;
        for (uint32_t x = 0; x < b.extent.x; ++x) {
          const T v = row[x];
          const double dv = static_cast<double>(v);
          s.sum += dv;
          s.sum_sq += dv * dv;
          s.lo = std::min(s.lo, v);
          s.hi = std::max(s.hi, v);
          s.same_bits = s.same_bits && same_bits(v, s.first);
          if constexpr (std::is_floating_point_v<T>) {
            s.any_nan = s.any_nan || std::isnan(v);
            s.any_infinite = s.any_infinite || std::isinf(v);
          }
        }
      }
    }
    s.n = b.voxel_count();
    if (!decide(s)) emit_voxels(key, b, s);
    return s;
  }

  static void combine(Summary<T>& into, const Summary<T>& c) {
    if (into.n == 0) {
      into = c;
      return;
    }
    into.sum += c.sum;
    into.sum_sq += c.sum_sq;
    into.n += c.n;
    into.lo = std::min(into.lo, c.lo);
    into.hi = std::max(into.hi, c.hi);
    into.same_bits = into.same_bits && c.same_bits && same_bits(into.first, c.first);
    into.any_nan = into.any_nan || c.any_nan;
    into.any_infinite = into.any_infinite || c.any_infinite;
  }

  // Sets s.homogeneous and s.value: every voxel within max_error of the value (bit-identical
  // when max_error is 0) and the variance within ν.
  bool decide(Summary<T>& s) const {
    s.homogeneous = false;
    if (s.any_nan) return false;  // NaN voxels keep their exact bits in a voxel leaf
    // An infinity is kept bit for bit: a leaf of one infinity alone, or a voxel leaf (a mean or
    // range with an infinity in it says nothing of the finite voxels).
    if (s.any_infinite && !s.same_bits) return false;
    if (variance(s) > options_.variance_threshold) return false;
    if (s.same_bits) {
      s.value = s.first;
    } else if (options_.ned > 0) {
      const double m = std::clamp(mean(s), static_cast<double>(s.lo), static_cast<double>(s.hi));
      if constexpr (std::is_floating_point_v<T>) {
        s.value = static_cast<T>(m);
      } else {
        s.value = static_cast<T>(std::nearbyint(m));
      }
      // Σ (v − value)² from the sums; the margin covers their rounding.
      const double v = static_cast<double>(s.value), n = static_cast<double>(s.n);
      const double sse = std::max(0.0, s.sum_sq - 2 * v * s.sum + n * v * v);
      if (std::sqrt(sse) / n > options_.ned * (1 - 1e-9)) return false;
    } else if (options_.max_error <= 0) {
      return false;
    } else {
      const double m = std::clamp(mean(s), static_cast<double>(s.lo), static_cast<double>(s.hi));
      if constexpr (std::is_floating_point_v<T>) {
        s.value = static_cast<T>(m);
      } else {
        s.value = static_cast<T>(std::nearbyint(m));
      }
      const double v = static_cast<double>(s.value);
      // Exact for f64 too (a rounded hi − v could pass a value just beyond the bound), and false
      // when the mean overflowed to NaN.
      if (!v4d::within_max_abs(static_cast<double>(s.hi), v, options_.max_error) ||
          !v4d::within_max_abs(v, static_cast<double>(s.lo), options_.max_error)) {
        return false;
      }
    }
    s.homogeneous = true;
    return true;
  }

  static double mean(const Summary<T>& s) { return s.sum / static_cast<double>(s.n); }
  static double variance(const Summary<T>& s) {
    if (s.same_bits) return 0;  // exactly, whatever the rounding of the sums
    const double m = mean(s);
    return std::max(0.0, s.sum_sq / static_cast<double>(s.n) - m * m);
  }

  void emit(const OctantKey& key, const Summary<T>& s) {
    if (same_bits(s.value, background_)) return;  // white
    Leaf leaf;
    leaf.key = key;
    leaf.kind = LeafKind::kHomogeneous;
    leaf.value = static_cast<double>(s.value);
    leaf.mean = mean(s);
    leaf.variance = variance(s);
    out_.push_back(std::move(leaf));
  }

  void emit_voxels(const OctantKey& key, const Box& b, const Summary<T>& s) {
    Leaf leaf;
    leaf.key = key;
    leaf.kind = LeafKind::kVoxels;
    leaf.mean = mean(s);
    leaf.variance = variance(s);
    leaf.voxels = box_voxels(volume_, b);
    out_.push_back(std::move(leaf));
  }

  const v4d::Volume& volume_;
  const Forest& forest_;
  const BuildOptions& options_;
  uint32_t root_;
  std::vector<Leaf>& out_;
  T background_;
};

}  // namespace

v4d::Result<std::vector<Leaf>> build_llo(const v4d::Volume& volume, const Forest& forest, const BuildOptions& options,
                                         v4d::ThreadPool* pool) {
  V4D_RETURN_ERROR_IF(volume.dims() != forest.dims(), ErrorCode::kInvalidArgument,
                      "the volume's dims are not the forest's");
  V4D_RETURN_ERROR_IF(!(options.max_error >= 0) || std::isinf(options.max_error), ErrorCode::kInvalidArgument,
                      "max_error must be finite and ≥ 0");
  V4D_RETURN_ERROR_IF(!(options.ned >= 0) || std::isinf(options.ned), ErrorCode::kInvalidArgument,
                      "ned must be finite and ≥ 0");
  V4D_RETURN_ERROR_IF(std::isnan(options.variance_threshold) || options.variance_threshold < 0,
                      ErrorCode::kInvalidArgument, "the variance threshold must be ≥ 0");
  std::vector<std::vector<Leaf>> per_root(forest.root_count());
  v4d::ThreadPool& p = pool ? *pool : v4d::default_thread_pool();
  p.parallel_for(per_root.size(), [&](size_t r) {
    v4d::visit_voxel_type(volume.type(), [&](auto tag) {
      RootBuilder<decltype(tag)>(volume, forest, options, static_cast<uint32_t>(r), per_root[r]).run();
    });
    std::sort(per_root[r].begin(), per_root[r].end(),
              [&](const Leaf& a, const Leaf& b) { return forest.order(a.key) < forest.order(b.key); });
  });
  std::vector<Leaf> leaves;
  for (auto& r : per_root) std::move(r.begin(), r.end(), std::back_inserter(leaves));
  return leaves;
}

std::vector<uint8_t> box_voxels(const v4d::Volume& volume, const Box& b) {
  const size_t vs = v4d::voxel_size(volume.type());
  std::vector<uint8_t> out(b.voxel_count() * vs);
  const uint8_t* all = volume.bytes().data();
  uint8_t* dst = out.data();
  const size_t row = size_t{b.extent.x} * vs;
  for_each_row(volume.dims(), b, [&](uint64_t i) {
    std::memcpy(dst, all + i * vs, row);
    dst += row;
    return true;
  });
  return out;
}

namespace {

void dense_walk(const v4d::Volume& volume, const Forest& forest, const OctantKey& node, std::vector<Leaf>& out) {
  if (node.depth == forest.max_depth()) {
    Leaf leaf;
    leaf.key = node;
    leaf.kind = LeafKind::kVoxels;
    leaf.voxels = box_voxels(volume, forest.box(node));
    out.push_back(std::move(leaf));
    return;
  }
  for (uint32_t c = 0; c < 8; ++c) {  // child order is Morton order: the forest's
    const OctantKey child = child_of(node, c);
    if (forest.contains(child)) dense_walk(volume, forest, child, out);
  }
}

}  // namespace

std::vector<Leaf> dense_llo(const v4d::Volume& volume, const Forest& forest) {
  std::vector<Leaf> out;
  for (uint32_t r = 0; r < forest.root_count(); ++r) dense_walk(volume, forest, {r, 0, 0, 0, 0}, out);
  return out;
}

void paint_leaf(const Forest& forest, const Leaf& leaf, v4d::Volume& out) {
  const Box b = forest.box(leaf.key);
  v4d::visit_voxel_type(out.type(), [&](auto tag) {
    using T = decltype(tag);
    T* all = out.voxels<T>().data();
    const T value = static_cast<T>(leaf.value);
    const T* src = reinterpret_cast<const T*>(leaf.voxels.data());
    for_each_row(out.dims(), b, [&](uint64_t i) {
      if (leaf.kind == LeafKind::kVoxels) {
        std::memcpy(all + i, src, b.extent.x * sizeof(T));
        src += b.extent.x;
      } else {
        std::fill(all + i, all + i + b.extent.x, value);
      }
      return true;
    });
  });
}

v4d::Status reconstruct_llo(const Forest& forest, v4d::VoxelType type, const std::vector<Leaf>& leaves,
                            double background, v4d::Volume& out) {
  out.reshape(forest.dims(), type);
  v4d::visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    auto all = out.voxels<T>();
    std::fill(all.begin(), all.end(), static_cast<T>(background));
  });
  for (const Leaf& leaf : leaves) {
    const Box b = forest.box(leaf.key);
    V4D_RETURN_ERROR_IF(leaf.kind == LeafKind::kVoxels &&
                            leaf.voxels.size() != b.voxel_count() * v4d::voxel_size(type),
                        ErrorCode::kInvalidArgument, "a voxel leaf does not hold its box's voxels");
    paint_leaf(forest, leaf, out);
  }
  return v4d::ok_status();
}

}  // namespace dllo
