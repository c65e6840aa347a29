#include "enc_gov.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <optional>
#include <unordered_map>

#include "v4d/block_coding.h"
#include "v4d/crc32.h"
#include "v4d/deflate.h"

namespace mvd::enc {

using format::BlockGrid;
using v4d::Dims;
using v4d::ErrorCode;
using v4d::Status;
using v4d::VoxelType;

GovBlocks::GovBlocks(const BlockGrid& grid, VoxelType type) : grid_(grid), type_(type) {
  offsets_.resize(grid.block_count() + 1);
  uint64_t offset = 0;
  for (uint64_t b = 0; b < grid.block_count(); ++b) {
    offsets_[b] = offset;
    offset += grid.shape(b).voxel_count() * v4d::voxel_size(type);
  }
  offsets_.back() = offset;
  step_bytes_ = offset;
}

void GovBlocks::add_step(const v4d::Volume& volume, v4d::ThreadPool& pool) {
  reserve(steps_ + 1);  // normally done once per GOV by the caller
  uint8_t* dst = data_.get() + steps_ * step_bytes_;
  const uint8_t* src = volume.bytes().data();
  const size_t vs = v4d::voxel_size(type_);
  const Dims d = grid_.volume;
  pool.parallel_for(grid_.block_count(), [&](size_t b) {
    const Dims o = grid_.origin(b), s = grid_.shape(b);
    uint8_t* out = dst + offsets_[b];
    for (uint32_t z = 0; z < s.z; ++z) {
      for (uint32_t y = 0; y < s.y; ++y) {
        const uint64_t from = ((uint64_t{o.z + z} * d.y + (o.y + y)) * d.x + o.x) * vs;
        std::memcpy(out, src + from, s.x * vs);
        out += s.x * vs;
      }
    }
  });
  ++steps_;
}

namespace {

constexpr uint32_t kNone = 0xFFFFFFFF;
// A lossy mode's block holding a NaN or an infinity: kept out of clustering, stored exactly
// (spec/mvd.md §Error modes), shared only with blocks of the same bits.
constexpr uint32_t kNonFinite = 0xFFFFFFFE;

template <class T>
bool all_finite(std::span<const T> voxels) {
  if constexpr (std::is_floating_point_v<T>) {
    return std::all_of(voxels.begin(), voxels.end(), [](T v) { return std::isfinite(v); });
  }
  return true;
}
constexpr int kMaxCandidates = 64;  // clusters examined per block beyond the previous-step one

// Mean of the block and of its eight octants: cheap lower bounds on L∞ and L2 distances, since
// |Δ mean of any subset| ≤ max |Δ voxel| and Σ countₒ·Δmeanₒ² ≤ Σ Δvoxel² (Cauchy–Schwarz).
struct Features {
  double mean = 0;
  std::array<double, 8> octant{};
};

struct OctantLayout {
  std::array<double, 8> count{};
  uint32_t hx, hy, hz;
  explicit OctantLayout(Dims s) : hx((s.x + 1) / 2), hy((s.y + 1) / 2), hz((s.z + 1) / 2) {
    for (uint32_t z = 0; z < s.z; ++z)
      for (uint32_t y = 0; y < s.y; ++y)
        for (uint32_t x = 0; x < s.x; ++x) count[octant(x, y, z)] += 1;
  }
  int octant(uint32_t x, uint32_t y, uint32_t z) const {
    return (x >= hx) | ((y >= hy) << 1) | ((z >= hz) << 2);
  }
};

template <class V>
Features features_of(const V* v, Dims s, const OctantLayout& layout) {
  Features f;
  std::array<double, 8> sum{};
  double total = 0;
  size_t i = 0;
  for (uint32_t z = 0; z < s.z; ++z)
    for (uint32_t y = 0; y < s.y; ++y)
      for (uint32_t x = 0; x < s.x; ++x, ++i) {
        const double value = static_cast<double>(v[i]);
        sum[layout.octant(x, y, z)] += value;
        total += value;
      }
  f.mean = total / static_cast<double>(s.voxel_count());
  for (int o = 0; o < 8; ++o) f.octant[o] = layout.count[o] > 0 ? sum[o] / layout.count[o] : 0.0;
  return f;
}

// The shape class of a block: which axes are cut short at the far edge. Blocks share KeyBlocks
// only within a class, since all blocks of a class have the same shape.
uint32_t shape_class(Dims shape, Dims block) {
  return (shape.x < block.x) | ((shape.y < block.y) << 1) | ((shape.z < block.z) << 2);
}

struct Cluster {
  uint32_t shape_class = 0;
  uint32_t first_t = 0;
  uint64_t first_b = 0;
  uint32_t members = 1;
  double radius = 0;  // upper bound on the distance of every member to the centroid
  Features features;  // of the centroid
  std::vector<double> centroid;  // empty while the only member is the first one
  std::multimap<double, uint32_t>::iterator index_entry;
};

// What a cluster becomes on disk.
struct KeyBlock {
  format::KeyBlockKind kind = format::KeyBlockKind::kVoxels;
  v4d::BlockCoding coding = v4d::BlockCoding::kPredictDeflate;
  Dims shape;
  double value = 0;
  std::vector<uint8_t> payload;
};

template <class T>
class Clusterer {
 public:
  Clusterer(const GovBlocks& gov, const EncoderOptions& options)
      : gov_(gov), options_(options), grid_(gov.grid()) {
    const bool integer = std::is_integral_v<T>;
    double bound = options.error_bound;
    if (integer && options.mode == ErrorMode::kMaxAbs) bound = std::floor(bound);
    bound_ = bound;
    // Quantization gets its share of a max-abs bound; the clustering the rest, less the rounding
    // of a centroid to the voxel type (0.5 for integers, a float's rounding for f32).
    if (options.mode == ErrorMode::kMaxAbs) {
      quantizer_bound_ = bound * std::clamp(options.quantizer_share, 0.0, 1.0);
      if (integer) quantizer_bound_ = std::floor(quantizer_bound_);
    }
    for (uint32_t c = 0; c < 8; ++c) layouts_.emplace_back(class_shape(c));
    for (uint32_t c = 0; c < 8; ++c) {
      const double m = static_cast<double>(class_shape(c).voxel_count());
      double limit = -1;  // < 0: only exact duplicates share
      if (options.mode == ErrorMode::kMaxAbs) {
        limit = (bound - quantizer_bound_) - (integer ? 0.5 : (bound - quantizer_bound_) * 1e-6);
      } else if (options.mode == ErrorMode::kNed) {
        limit = bound - (integer ? 0.5 / std::sqrt(m) : bound * 1e-6);
      }
      cluster_limit_[c] = limit;
    }
  }

  void run(std::vector<uint32_t>& assign, uint64_t& empty_blocks) {
    const uint64_t nb = grid_.block_count();
    assign.assign(uint64_t{gov_.steps()} * nb, kNone);
    for (uint32_t t = 0; t < gov_.steps(); ++t) {
      for (uint64_t b = 0; b < nb; ++b) {
        auto bytes = gov_.block(t, b);
        if (std::all_of(bytes.begin(), bytes.end(), [](uint8_t v) { return v == 0; })) {
          ++empty_blocks;
          continue;
        }
        if (options_.mode != ErrorMode::kLossless && !all_finite(gov_.template voxels<T>(t, b))) {
          assign[t * nb + b] = kNonFinite;
          continue;
        }
        const uint32_t previous = t > 0 ? assign[(t - 1) * nb + b] : kNone;
        assign[t * nb + b] = place(t, b, previous < clusters_.size() ? previous : kNone);
      }
    }
  }

  std::vector<Cluster>& clusters() { return clusters_; }
  double bound() const { return bound_; }
  double quantizer_bound() const { return quantizer_bound_; }

 private:
  Dims class_shape(uint32_t c) const {
    const Dims v = grid_.volume, bl = grid_.block;
    auto edge = [](uint32_t n, uint32_t b) { return n % b == 0 ? b : n % b; };
    return {c & 1 ? edge(v.x, bl.x) : bl.x, c & 2 ? edge(v.y, bl.y) : bl.y,
            c & 4 ? edge(v.z, bl.z) : bl.z};
  }

  // Distance from the block to a cluster's centroid (L∞, or NED), stopping once above `limit`.
  double distance(std::span<const T> block, const Cluster& c, double limit) const {
    const bool ned = options_.mode == ErrorMode::kNed;
    const size_t n = block.size();
    const double m = static_cast<double>(n);
    const double sq_limit = limit * m * (limit * m);
    auto run = [&](auto centroid) {
      double d = 0;
      for (size_t i = 0; i < n; ++i) {
        const double diff = static_cast<double>(block[i]) - static_cast<double>(centroid[i]);
        if (ned) {
          d += diff * diff;
          if (d > sq_limit) return std::sqrt(d) / m;
        } else if (std::fabs(diff) > d) {
          d = std::fabs(diff);
          if (d > limit) return d;
        }
      }
      return ned ? std::sqrt(d) / m : d;
    };
    if (c.centroid.empty()) return run(gov_.template voxels<T>(c.first_t, c.first_b).data());
    return run(c.centroid.data());
  }

  double lower_bound(const Features& f, const Cluster& c, uint32_t cls, double m) const {
    if (options_.mode == ErrorMode::kNed) {
      double s = 0;
      for (int o = 0; o < 8; ++o) s += layouts_[cls].count[o] * (f.octant[o] - c.features.octant[o]) * (f.octant[o] - c.features.octant[o]);
      return std::sqrt(s) / m;
    }
    double lb = std::fabs(f.mean - c.features.mean);
    for (int o = 0; o < 8; ++o) {
      if (layouts_[cls].count[o] > 0) lb = std::max(lb, std::fabs(f.octant[o] - c.features.octant[o]));
    }
    return lb;
  }

  // The thesis's insertion test: with d the distance to the centroid and T the member count after
  // insertion, every member stays within R' = max(R + d/T, d(T−1)/T) of the new centroid.
  static double radius_after(const Cluster& c, double d) {
    const double t = c.members + 1.0;
    return std::max(c.radius + d / t, d * (t - 1) / t);
  }
  // The largest d that radius_after keeps within `limit`.
  static double distance_limit(const Cluster& c, double limit) {
    const double t = c.members + 1.0;
    return std::min(limit * t / (t - 1), (limit - c.radius) * t);
  }

  uint32_t place(uint32_t t, uint64_t b, uint32_t previous) {
    const Dims shape = grid_.shape(b);
    const uint32_t cls = shape_class(shape, grid_.block);
    const auto block = gov_.template voxels<T>(t, b);
    const double limit = cluster_limit_[cls];
    if (options_.mode == ErrorMode::kLossless || limit < 0) return place_exact(t, b, cls);

    const Features f = features_of(block.data(), shape, layouts_[cls]);
    const double m = static_cast<double>(block.size());
    uint32_t best = kNone;
    double best_d = 0;
    auto consider = [&](uint32_t id) {
      const Cluster& c = clusters_[id];
      const double dl = distance_limit(c, limit);
      if (dl < 0 || lower_bound(f, c, cls, m) > dl) return;
      const double cap = best == kNone ? dl : std::min(dl, best_d);
      const double d = distance(block, c, cap);
      if (d <= cap && radius_after(c, d) <= limit && (best == kNone || d < best_d)) {
        best = id;
        best_d = d;
      }
    };
    // The same location in the previous step first: in coherent data it is usually the match.
    if (previous != kNone) consider(previous);
    if (best == kNone) {
      auto& index = mean_index_[cls];
      // |Δ mean| bounds the distance from below; an insertion needs d ≤ 2·limit.
      const double window = options_.mode == ErrorMode::kNed ? 2 * limit * std::sqrt(m) : 2 * limit;
      auto hi = index.lower_bound(f.mean);
      auto lo = hi;
      for (int examined = 0; examined < kMaxCandidates; ++examined) {
        const bool hi_ok = hi != index.end() && hi->first - f.mean <= window;
        const bool lo_ok = lo != index.begin() && f.mean - std::prev(lo)->first <= window;
        if (!hi_ok && !lo_ok) break;
        if (hi_ok && (!lo_ok || hi->first - f.mean <= f.mean - std::prev(lo)->first)) {
          consider((hi++)->second);
        } else {
          consider((--lo)->second);
        }
      }
    }
    if (best == kNone) return new_cluster(t, b, cls, f);
    insert(best, block, f, best_d);
    return best;
  }

  // Lossless (or a bound too tight to share anything): only bit-identical blocks share a
  // KeyBlock, found by a hash of the bytes and confirmed byte by byte.
  uint32_t place_exact(uint32_t t, uint64_t b, uint32_t cls) {
    auto bytes = gov_.block(t, b);
    const uint64_t key = (uint64_t{v4d::crc32(bytes)} << 3) | cls;
    auto& bucket = exact_[key];
    for (uint32_t id : bucket) {
      const Cluster& c = clusters_[id];
      auto other = gov_.block(c.first_t, c.first_b);
      if (other.size() == bytes.size() && std::memcmp(other.data(), bytes.data(), bytes.size()) == 0) {
        ++clusters_[id].members;
        return id;
      }
    }
    Cluster c;
    c.shape_class = cls;
    c.first_t = t;
    c.first_b = b;
    clusters_.push_back(std::move(c));
    bucket.push_back(static_cast<uint32_t>(clusters_.size() - 1));
    return static_cast<uint32_t>(clusters_.size() - 1);
  }

  uint32_t new_cluster(uint32_t t, uint64_t b, uint32_t cls, const Features& f) {
    Cluster c;
    c.shape_class = cls;
    c.first_t = t;
    c.first_b = b;
    c.features = f;
    const uint32_t id = static_cast<uint32_t>(clusters_.size());
    c.index_entry = mean_index_[cls].emplace(f.mean, id);
    clusters_.push_back(std::move(c));
    return id;
  }

  void insert(uint32_t id, std::span<const T> block, const Features& f, double d) {
    Cluster& c = clusters_[id];
    c.radius = radius_after(c, d);
    if (c.centroid.empty()) {
      auto first = gov_.template voxels<T>(c.first_t, c.first_b);
      c.centroid.assign(first.begin(), first.end());
    }
    const double t = c.members + 1.0;
    for (size_t i = 0; i < block.size(); ++i) c.centroid[i] += (static_cast<double>(block[i]) - c.centroid[i]) / t;
    c.features.mean += (f.mean - c.features.mean) / t;
    for (int o = 0; o < 8; ++o) c.features.octant[o] += (f.octant[o] - c.features.octant[o]) / t;
    ++c.members;
    auto& index = mean_index_[c.shape_class];
    index.erase(c.index_entry);
    c.index_entry = index.emplace(c.features.mean, id);
  }

  const GovBlocks& gov_;
  const EncoderOptions& options_;
  const BlockGrid& grid_;
  double bound_ = 0, quantizer_bound_ = 0;
  std::array<double, 8> cluster_limit_{};
  std::vector<OctantLayout> layouts_;
  std::vector<Cluster> clusters_;
  std::array<std::multimap<double, uint32_t>, 8> mean_index_;
  std::unordered_map<uint64_t, std::vector<uint32_t>> exact_;
};

template <class T>
T round_to(double v) {
  if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(v);
  } else {
    return static_cast<T>(std::clamp<double>(std::nearbyint(v), std::numeric_limits<T>::min(),
                                             std::numeric_limits<T>::max()));
  }
}

// Error of a block against decoded values: max |Δ| and NED.
template <class T, class U>
std::pair<double, double> block_error(std::span<const T> a, const U* b) {
  double max_abs = 0, sum_sq = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = static_cast<double>(a[i]) - static_cast<double>(b[i]);
    // f64: the difference rounds, so the max-abs check gets it rounded up (exact for the others).
    const double abs_d = std::is_same_v<T, double> ? v4d::abs_difference_up(a[i], b[i]) : std::fabs(d);
    max_abs = std::max(max_abs, abs_d);
    sum_sq += d * d;
  }
  return {max_abs, std::sqrt(sum_sq) / static_cast<double>(a.size())};
}

struct Member {
  uint32_t t;
  uint64_t b;
};

// Chooses the on-disk form of one cluster and checks every member against the decoded values.
// Members that the decoded KeyBlock does not keep within the bound (floating-point rounding can
// make the radius estimate a hair optimistic) are returned as orphans.
template <class T>
v4d::Result<KeyBlock> make_keyblock(const Clusterer<T>& clusterer, const Cluster& c, const GovBlocks& gov,
                                    std::span<const Member> members, const EncoderOptions& options,
                                    std::vector<Member>& orphans, double& max_abs, double& max_ned) {
  const Dims shape = gov.grid().shape(c.first_b);
  const size_t n = shape.voxel_count();
  std::vector<T> k(n);
  if (c.centroid.empty()) {
    auto first = gov.template voxels<T>(c.first_t, c.first_b);
    std::copy(first.begin(), first.end(), k.begin());
  } else {
    for (size_t i = 0; i < n; ++i) k[i] = round_to<T>(c.centroid[i]);
  }
  const double bound = clusterer.bound();
  auto within = [&](const std::pair<double, double>& e) {
    switch (options.mode) {
      case ErrorMode::kLossless: return e.first == 0.0;
      case ErrorMode::kMaxAbs: return e.first <= bound;
      case ErrorMode::kNed: return e.second <= bound;
    }
    return false;
  };
  KeyBlock kb;
  kb.shape = shape;

  // Homogeneous: one value for the whole block, when every member stays within the bound.
  // Lossless needs every voxel bit-identical (and, for f32, finite, so the value survives f64).
  std::optional<T> value;
  if (options.mode == ErrorMode::kLossless) {
    const bool same = std::all_of(k.begin(), k.end(), [&](T v) { return std::memcmp(&v, &k[0], sizeof(T)) == 0; });
    if (same && std::isfinite(static_cast<double>(k[0]))) value = k[0];
  } else {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
    for (T v : k) {
      lo = std::min(lo, static_cast<double>(v));
      hi = std::max(hi, static_cast<double>(v));
      sum += static_cast<double>(v);
    }
    value = options.mode == ErrorMode::kMaxAbs ? round_to<T>((lo + hi) / 2) : round_to<T>(sum / n);
  }
  if (value) {
    std::vector<T> flat(n, *value);
    bool all = true;
    double worst_abs = 0, worst_ned = 0;
    for (const Member& m : members) {
      const auto e = block_error(gov.template voxels<T>(m.t, m.b), flat.data());
      if (!within(e)) {
        all = false;
        break;
      }
      worst_abs = std::max(worst_abs, e.first);
      worst_ned = std::max(worst_ned, e.second);
    }
    if (all) {
      kb.kind = format::KeyBlockKind::kHomogeneous;
      kb.coding = v4d::BlockCoding::kRaw;
      kb.value = static_cast<double>(*value);
      max_abs = std::max(max_abs, worst_abs);
      max_ned = std::max(max_ned, worst_ned);
      return kb;
    }
  }

  const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(k.data()), n * sizeof(T));
  const double q = options.mode == ErrorMode::kMaxAbs ? clusterer.quantizer_bound() : 0.0;
  V4D_ASSIGN_OR_RETURN(v4d::AutoEncodedBlock chosen,
                       v4d::encode_block_auto(gov.type(), shape, bytes, q, options.payload_entropy));
  kb.coding = chosen.coding;
  v4d::EncodedBlock& enc = chosen.block;
  kb.payload = std::move(enc.payload);
  const T* decoded = reinterpret_cast<const T*>(enc.reconstruction.data());
  for (const Member& m : members) {
    const auto e = block_error(gov.template voxels<T>(m.t, m.b), decoded);
    if (within(e)) {
      max_abs = std::max(max_abs, e.first);
      max_ned = std::max(max_ned, e.second);
    } else {
      orphans.push_back(m);
    }
  }
  return kb;
}

// A block that is its own KeyBlock, stored losslessly (orphans of the check above).
v4d::Result<KeyBlock> make_exact_keyblock(const GovBlocks& gov, const Member& m, v4d::EntropyOptions entropy) {
  KeyBlock kb;
  kb.shape = gov.grid().shape(m.b);
  V4D_ASSIGN_OR_RETURN(v4d::AutoEncodedBlock chosen, v4d::encode_block_auto(gov.type(), kb.shape, gov.block(m.t, m.b), 0, entropy));
  kb.coding = chosen.coding;
  kb.payload = std::move(chosen.block.payload);
  return kb;
}

// Serializes a table of u32 entries in the smallest of the three table codings.
v4d::Result<std::pair<format::TableCoding, std::vector<uint8_t>>> encode_table(
    const std::vector<uint32_t>& table, const std::vector<uint32_t>* previous, int level) {
  v4d::ByteWriter raw;
  for (uint32_t e : table) raw.u32(e);
  std::pair<format::TableCoding, std::vector<uint8_t>> best{format::TableCoding::kRaw, raw.take()};
  V4D_ASSIGN_OR_RETURN(auto deflated, v4d::deflate_compress(best.second, level));
  if (deflated.size() < best.second.size()) best = {format::TableCoding::kDeflate, std::move(deflated)};
  if (previous != nullptr) {
    v4d::ByteWriter delta;
    for (size_t i = 0; i < table.size(); ++i) delta.u32(table[i] - (*previous)[i]);
    V4D_ASSIGN_OR_RETURN(auto packed, v4d::deflate_compress(delta.data(), level));
    if (packed.size() < best.second.size()) best = {format::TableCoding::kDeflateDelta, std::move(packed)};
  }
  return best;
}

// The automatic quantizer share: sample the L∞ distance between blocks at the same location in
// successive steps that differ. If the median is beyond what clustering with half the budget
// could accept (2·limit, see Clusterer::place), blocks will not share KeyBlocks and the whole
// bound is better spent on quantization. Blocks that stay the same count for neither: they share
// one KeyBlock at any share (exact duplicates always do). Counted in, they made the median 0 on a
// series whose changes are all far apart but that keeps most blocks as they were (the 32-step
// vessels without noise at 1 %: 298:1 with half the bound for clustering, 393:1 with none).
template <class T>
double automatic_quantizer_share(const GovBlocks& gov, double bound) {
  const uint64_t nb = gov.grid().block_count();
  if (gov.steps() < 2 || nb == 0) return 0.5;
  const bool integer = std::is_integral_v<T>;
  const double half = integer ? std::floor(bound * 0.5) : bound * 0.5;
  const double reach = 2 * ((bound - half) - (integer ? 0.5 : 0.0));
  const uint64_t stride = std::max<uint64_t>(1, nb * (gov.steps() - 1) / 256);
  std::vector<double> distances;
  for (uint64_t k = 0; k < nb * (gov.steps() - 1); k += stride) {
    const uint32_t t = static_cast<uint32_t>(1 + k / nb);
    const uint64_t b = k % nb;
    auto a = gov.template voxels<T>(t, b), p = gov.template voxels<T>(t - 1, b);
    double d = 0;
    for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(static_cast<double>(a[i]) - static_cast<double>(p[i])));
    // Empty blocks, and others that stay the same, share anyway; non-finite ones are stored exactly.
    if (d > 0 && std::isfinite(d)) distances.push_back(d);
  }
  if (distances.empty()) return 0.5;
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
  return distances[distances.size() / 2] <= reach ? 0.5 : 1.0;
}

// Every block the clusterer left out for its NaN or infinite voxels gets an exact KeyBlock; blocks
// of the same bits share one (a masked region that stays the same), its LVN their last step.
v4d::Status add_non_finite_keyblocks(const GovBlocks& gov, uint32_t first_step, v4d::EntropyOptions entropy,
                                     std::vector<uint32_t>& assign, std::vector<KeyBlock>& keyblocks,
                                     std::vector<uint32_t>& number, std::vector<uint32_t>& last_use) {
  const uint64_t nb = gov.grid().block_count();
  std::map<std::pair<uint64_t, std::string>, uint32_t> by_bits;  // (shape class via b's shape, bytes)
  for (uint32_t t = 0; t < gov.steps(); ++t) {
    for (uint64_t b = 0; b < nb; ++b) {
      if (assign[t * nb + b] != kNonFinite) continue;
      const auto bytes = gov.block(t, b);
      const Dims shape = gov.grid().shape(b);
      const uint64_t shape_key = (uint64_t{shape.x} << 42) | (uint64_t{shape.y} << 21) | shape.z;
      auto [it, fresh] = by_bits.try_emplace({shape_key, std::string(bytes.begin(), bytes.end())},
                                             static_cast<uint32_t>(keyblocks.size()));
      if (fresh) {
        V4D_ASSIGN_OR_RETURN(KeyBlock kb, make_exact_keyblock(gov, {t, b}, entropy));
        keyblocks.push_back(std::move(kb));
        number.push_back(kNone);
        last_use.push_back(0);
      }
      assign[t * nb + b] = it->second;
      last_use[it->second] = first_step + t;
    }
  }
  return v4d::ok_status();
}

template <class T>
v4d::Result<GovResult> encode_gov_typed(const GovBlocks& gov, uint32_t first_step, const EncoderOptions& requested,
                                        v4d::ThreadPool& pool, v4d::gov::Writer& out) {
  GovResult result;
  EncoderOptions options = requested;
  if (options.mode == ErrorMode::kMaxAbs && options.quantizer_share < 0) {
    options.quantizer_share = automatic_quantizer_share<T>(gov, options.error_bound);
  }
  result.quantizer_share = options.quantizer_share;
  Clusterer<T> clusterer(gov, options);
  std::vector<uint32_t> assign;
  clusterer.run(assign, result.empty_blocks);
  auto& clusters = clusterer.clusters();
  const uint64_t nb = gov.grid().block_count();

  // Members of every cluster, in scan order (CSR).
  std::vector<uint64_t> start(clusters.size() + 1, 0);
  for (uint32_t id : assign) if (id < clusters.size()) ++start[id + 1];
  for (size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<Member> members(start.back());
  {
    std::vector<uint64_t> fill(start.begin(), start.end() - 1);
    for (uint32_t t = 0; t < gov.steps(); ++t)
      for (uint64_t b = 0; b < nb; ++b)
        if (uint32_t id = assign[t * nb + b]; id < clusters.size()) members[fill[id]++] = {t, b};
  }

  // Step by step: the KeyBlocks first used at step t are made (in parallel, each cluster writing
  // only its own slot), the step record is written out, and their payloads are freed. The
  // encoder thus holds the GOV's blocks plus about one step of payloads, never the whole GOV's
  // output. The GOV header, whose sizes are known only at the end, is patched last.
  std::vector<std::vector<uint32_t>> first_used_at(gov.steps());
  for (uint32_t id = 0; id < clusters.size(); ++id) {
    if (start[id + 1] > start[id]) first_used_at[members[start[id]].t].push_back(id);
  }
  std::vector<KeyBlock> keyblocks(clusters.size());
  std::vector<uint32_t> number(clusters.size(), kNone), last_use(clusters.size(), 0);
  V4D_RETURN_IF_ERROR(add_non_finite_keyblocks(gov, first_step, options.payload_entropy, assign, keyblocks, number,
                                               last_use));
  V4D_RETURN_IF_ERROR(out.begin_gov(first_step));
  uint64_t gov_size = format::kGovHeaderSize;
  uint32_t next_number = 0;
  std::vector<uint32_t> table(nb), previous;
  for (uint32_t t = 0; t < gov.steps(); ++t) {
    const std::vector<uint32_t>& ids = first_used_at[t];
    std::vector<std::vector<Member>> orphans(ids.size());
    std::vector<double> max_abs(ids.size(), 0), max_ned(ids.size(), 0);
    std::vector<Status> status(ids.size());
    pool.parallel_for(ids.size(), [&](size_t i) {
      const uint32_t id = ids[i];
      auto kb = make_keyblock(clusterer, clusters[id], gov,
                              std::span(members).subspan(start[id], start[id + 1] - start[id]), options,
                              orphans[i], max_abs[i], max_ned[i]);
      if (kb.ok()) keyblocks[id] = std::move(kb).value();
      else status[i] = kb.status();
    });
    for (const Status& st : status) V4D_RETURN_IF_ERROR(st);
    for (size_t i = 0; i < ids.size(); ++i) {
      result.max_abs_error = std::max(result.max_abs_error, max_abs[i]);
      result.max_ned = std::max(result.max_ned, max_ned[i]);
      for (const Member& m : orphans[i]) {
        V4D_ASSIGN_OR_RETURN(KeyBlock kb, make_exact_keyblock(gov, m, options.payload_entropy));
        assign[m.t * nb + m.b] = static_cast<uint32_t>(keyblocks.size());
        keyblocks.push_back(std::move(kb));
        number.push_back(kNone);
        last_use.push_back(first_step + m.t);
      }
      // The cluster's last volume number, over the members it kept.
      const uint32_t id = ids[i];
      for (uint64_t j = start[id]; j < start[id + 1]; ++j) {
        if (assign[members[j].t * nb + members[j].b] == id) last_use[id] = first_step + members[j].t;
      }
    }

    std::vector<uint32_t> fresh;
    for (uint64_t b = 0; b < nb; ++b) {
      const uint32_t id = assign[t * nb + b];
      if (id == kNone) {
        table[b] = format::kEmptyBlock;
        continue;
      }
      if (number[id] == kNone) {
        number[id] = next_number++;
        fresh.push_back(id);
      }
      table[b] = number[id];
    }
    V4D_ASSIGN_OR_RETURN(auto coded, encode_table(table, t > 0 ? &previous : nullptr, options.deflate_level));
    // The KeyBlock record headers; payloads go out from the KeyBlocks themselves, so the step's
    // payloads are never copied into one buffer.
    std::vector<v4d::ByteWriter> heads(fresh.size());
    uint64_t keyblocks_size = 0;
    for (size_t i = 0; i < fresh.size(); ++i) {
      const KeyBlock& kb = keyblocks[fresh[i]];
      format::KeyBlockRecordHeader h;
      h.kind = kb.kind;
      h.coding = kb.coding;
      h.shape = kb.shape;
      h.last_volume_number = last_use[fresh[i]];
      h.value = kb.value;
      h.payload_size = kb.payload.size();
      format::write_keyblock_record_header(heads[i], h);
      keyblocks_size += heads[i].size() + kb.payload.size();
      if (kb.kind == format::KeyBlockKind::kHomogeneous) ++result.homogeneous;
      else ++result.voxel_keyblocks;
    }
    format::StepRecordHeader s;
    s.step = first_step + t;
    s.new_keyblock_count = static_cast<uint32_t>(fresh.size());
    s.table_coding = coded.first;
    s.table_size = static_cast<uint32_t>(coded.second.size());
    s.keyblocks_size = keyblocks_size;
    v4d::ByteWriter head;
    format::write_step_record_header(head, s);
    uint32_t crc = v4d::crc32(head.data().first(24));
    crc = v4d::crc32(coded.second, crc);
    for (size_t i = 0; i < fresh.size(); ++i) {
      crc = v4d::crc32(heads[i].data(), crc);
      crc = v4d::crc32(keyblocks[fresh[i]].payload, crc);
    }
    s.crc = crc;
    v4d::ByteWriter sealed;
    format::write_step_record_header(sealed, s);
    V4D_RETURN_IF_ERROR(out.append(sealed.data()));
    V4D_RETURN_IF_ERROR(out.append(coded.second));
    for (size_t i = 0; i < fresh.size(); ++i) {
      std::vector<uint8_t>& payload = keyblocks[fresh[i]].payload;
      V4D_RETURN_IF_ERROR(out.append(heads[i].data()));
      V4D_RETURN_IF_ERROR(out.append(payload));
      std::vector<uint8_t>().swap(payload);
    }
    gov_size += sealed.size() + coded.second.size() + keyblocks_size;
    previous = table;
  }
  result.keyblock_count = next_number;
  result.size = gov_size;
  V4D_RETURN_IF_ERROR(out.end_gov(gov.steps(), next_number));
  return result;
}

}  // namespace

v4d::Result<GovResult> encode_gov(const GovBlocks& gov, uint32_t first_step, const EncoderOptions& options,
                                  v4d::ThreadPool& pool, v4d::gov::Writer& out) {
  return v4d::visit_voxel_type(gov.type(), [&](auto tag) {
    return encode_gov_typed<decltype(tag)>(gov, first_step, options, pool, out);
  });
}

}  // namespace mvd::enc
