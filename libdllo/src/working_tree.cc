#include "dllo/working_tree.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <string>
#include <utility>

namespace dllo {

using v4d::ErrorCode;

WorkingTree::WorkingTree(const Forest& forest, v4d::VoxelType type, double background)
    : forest_(forest), type_(type), background_(background) {}

v4d::Status WorkingTree::check(const Leaf& leaf) const {
  V4D_RETURN_ERROR_IF(!forest_.contains(leaf.key), ErrorCode::kCorrupt, "octant key outside the tree");
  if (leaf.kind == LeafKind::kVoxels) {
    V4D_RETURN_ERROR_IF(leaf.key.depth != forest_.max_depth(), ErrorCode::kCorrupt,
                        "a voxel leaf above the minimum leaf size");
    V4D_RETURN_ERROR_IF(leaf.voxels.size() != forest_.box(leaf.key).voxel_count() * v4d::voxel_size(type_),
                        ErrorCode::kCorrupt, "a voxel leaf does not hold its box's voxels");
  } else {
    V4D_RETURN_ERROR_IF(leaf.kind != LeafKind::kHomogeneous || !leaf.voxels.empty(), ErrorCode::kCorrupt,
                        "unknown leaf kind");
  }
  return v4d::ok_status();
}

void WorkingTree::keep_buffer(Leaf& leaf) {
  const uint64_t bytes = leaf.voxels.capacity();
  if (bytes == 0 || spare_bytes_ + bytes > kSpareBytes) return;
  spare_bytes_ += bytes;
  spare_.push_back(std::move(leaf.voxels));
}

std::vector<uint8_t> WorkingTree::take_buffer(size_t bytes) {
  std::vector<uint8_t> buffer;
  if (!spare_.empty()) {
    buffer = std::move(spare_.back());
    spare_.pop_back();
    spare_bytes_ -= buffer.capacity();
  }
  buffer.resize(bytes);  // zeroes only what lies past its old size
  return buffer;
}

std::vector<uint8_t> WorkingTree::take_voxels(const OctantKey& key) {
  auto it = leaves_.find(forest_.order(key));
  if (it == leaves_.end() || !(it->second.key == key) || it->second.kind != LeafKind::kVoxels) return {};
  return std::move(it->second.voxels);
}

void WorkingTree::clear() {
  for (auto& [order, leaf] : leaves_) keep_buffer(leaf);
  leaves_.clear();
}

v4d::Status WorkingTree::reset(std::vector<Leaf> leaves) {
  clear();
  for (Leaf& leaf : leaves) {
    V4D_RETURN_IF_ERROR(check(leaf));
    const uint64_t o = forest_.order(leaf.key), end = o + forest_.span(leaf.key.depth);
    // Leaves must not overlap: neither the one before nor the one after may reach into this one.
    auto after = leaves_.lower_bound(o);
    V4D_RETURN_ERROR_IF(after != leaves_.end() && after->first < end, ErrorCode::kCorrupt, "overlapping octants");
    if (after != leaves_.begin()) {
      auto before = std::prev(after);
      V4D_RETURN_ERROR_IF(before->first + forest_.span(before->second.key.depth) > o, ErrorCode::kCorrupt,
                          "overlapping octants");
    }
    leaves_.emplace(o, std::move(leaf));
  }
  return v4d::ok_status();
}

bool WorkingTree::occupied(const OctantKey& key) const {
  const uint64_t o = forest_.order(key), end = o + forest_.span(key.depth);
  auto it = leaves_.lower_bound(o);
  if (it != leaves_.end() && it->first < end) return true;
  if (it == leaves_.begin()) return false;
  --it;
  return it->first + forest_.span(it->second.key.depth) > o;
}

void WorkingTree::split_ancestor(const OctantKey& key) {
  const uint64_t o = forest_.order(key);
  while (true) {
    auto it = leaves_.upper_bound(o);
    if (it == leaves_.begin()) return;
    --it;
    const OctantKey a = it->second.key;
    if (a.depth >= key.depth || it->first + forest_.span(a.depth) <= o) return;
    // A homogeneous leaf above the node (voxel leaves are at the deepest level): its children
    // take its value, and the loop goes on with the one that holds the node.
    Leaf parent = std::move(it->second);
    leaves_.erase(it);
    for (uint32_t i = 0; i < 8; ++i) {
      const OctantKey c = child_of(a, i);
      if (!forest_.contains(c)) continue;
      Leaf child = parent;
      child.key = c;
      leaves_.emplace(forest_.order(c), std::move(child));
    }
  }
}

v4d::Status WorkingTree::apply(const Change& change) { return apply(Change(change)); }

v4d::Status WorkingTree::apply(Change&& change) {
  V4D_RETURN_ERROR_IF(!forest_.contains(change.key), ErrorCode::kCorrupt, "octant key outside the tree");
  if (!change.pseudo_empty) {
    V4D_RETURN_IF_ERROR(check(change.leaf));
    V4D_RETURN_ERROR_IF(!(change.leaf.key == change.key), ErrorCode::kCorrupt, "a change's leaf is not at its key");
  }
  split_ancestor(change.key);
  const uint64_t o = forest_.order(change.key);
  const auto first = leaves_.lower_bound(o), last = leaves_.lower_bound(o + forest_.span(change.key.depth));
  for (auto it = first; it != last; ++it) keep_buffer(it->second);
  leaves_.erase(first, last);
  if (!change.pseudo_empty) leaves_.emplace(o, std::move(change.leaf));
  return v4d::ok_status();
}

v4d::Status WorkingTree::reconstruct(v4d::Volume& out) const {
  out.reshape(forest_.dims(), type_);
  v4d::visit_voxel_type(type_, [&](auto tag) {
    using T = decltype(tag);
    auto all = out.voxels<T>();
    std::fill(all.begin(), all.end(), static_cast<T>(background_));
  });
  for (const auto& [order, leaf] : leaves_) paint_leaf(forest_, leaf, out);
  return v4d::ok_status();
}

void WorkingTree::reconstruct_over(v4d::Volume& out, std::span<const OctantKey> changed) const {
  for (const OctantKey& key : changed) {
    const Box box = forest_.box(key);
    v4d::visit_voxel_type(type_, [&](auto tag) {
      using T = decltype(tag);
      T* all = out.voxels<T>().data();
      const T background = static_cast<T>(background_);
      for_each_row(out.dims(), box, [&](uint64_t i) {
        std::fill(all + i, all + i + box.extent.x, background);
        return true;
      });
    });
    const uint64_t o = forest_.order(key);
    const auto inside = leaves_.lower_bound(o);
    // A leaf before the node's first order that reaches into it covers it from above.
    if (inside != leaves_.begin()) {
      const auto& [order, leaf] = *std::prev(inside);
      if (order + forest_.span(leaf.key.depth) > o) paint_leaf(forest_, leaf, out);
    }
    for (auto it = inside; it != leaves_.end() && it->first < o + forest_.span(key.depth); ++it) paint_leaf(forest_, it->second, out);
  }
}

namespace {

// Whether every voxel of `box` in `decoded` is within max_error of `next` (bit-identical when 0).
// A NaN or infinite voxel on either side meets the bound only bit for bit (spec/dllo.md §Error
// modes): the test is written so that a NaN fails the comparison, then the bits decide.
bool within(const v4d::Volume& decoded, const v4d::Volume& next, const Box& box, double max_error) {
  return v4d::visit_voxel_type(next.type(), [&](auto tag) {
    using T = decltype(tag);
    auto a = decoded.voxels<T>();
    auto b = next.voxels<T>();
    return for_each_row(next.dims(), box, [&](uint64_t i) {
      if (max_error <= 0) return std::memcmp(a.data() + i, b.data() + i, box.extent.x * sizeof(T)) == 0;
      for (uint32_t x = 0; x < box.extent.x; ++x) {
        // Exact for f64, whose difference rounds; a NaN or infinity passes only bit for bit.
        bool close;
        if constexpr (std::is_same_v<T, double>) {
          close = v4d::within_max_abs(a[i + x], b[i + x], max_error);
        } else {
          close = std::fabs(static_cast<double>(a[i + x]) - static_cast<double>(b[i + x])) <= max_error;
        }
        if (close && std::isfinite(static_cast<double>(b[i + x]))) continue;
        if (std::memcmp(a.data() + i + x, b.data() + i + x, sizeof(T)) != 0) return false;
      }
      return true;
    });
  });
}

// Whether `box` holds the same bits in both volumes.
bool same_bits(const v4d::Volume& decoded, const v4d::Volume& next, const Box& box) {
  const size_t size = v4d::voxel_size(next.type());
  return for_each_row(next.dims(), box, [&](uint64_t i) {
    return std::memcmp(decoded.bytes().data() + i * size, next.bytes().data() + i * size, box.extent.x * size) == 0;
  });
}

class Differ {
 public:
  Differ(const std::vector<Leaf>& llo, const v4d::Volume& next, double max_error, double ned, WorkingTree& state,
         v4d::Volume& decoded)
      : llo_(llo), next_(next), max_error_(max_error), ned_(ned), state_(state), decoded_(decoded),
        forest_(state.forest()) {
    orders_.reserve(llo.size());
    for (const Leaf& l : llo) orders_.push_back(forest_.order(l.key));
  }

  v4d::Result<std::vector<Change>> run() {
    V4D_RETURN_ERROR_IF(!std::is_sorted(orders_.begin(), orders_.end()), ErrorCode::kInvalidArgument,
                        "the LLO's leaves are not in forest order");
    for (uint32_t r = 0; r < forest_.root_count(); ++r) V4D_RETURN_IF_ERROR(walk({r, 0, 0, 0, 0}));
    return std::move(changes_);
  }

 private:
  v4d::Status walk(const OctantKey& node) {
    const uint64_t o = forest_.order(node), end = o + forest_.span(node.depth);
    const size_t i = static_cast<size_t>(std::lower_bound(orders_.begin(), orders_.end(), o) - orders_.begin());
    const Box box = forest_.box(node);
    if (i < orders_.size() && orders_[i] == o && llo_[i].key.depth == node.depth) {  // a leaf of the new LLO
      if (!meets_bound(box)) return change({node, false, llo_[i]});
      return v4d::ok_status();
    }
    if (i == orders_.size() || orders_[i] >= end) {  // white in the new LLO
      if (!meets_bound(box)) return change({node, true, {}});
      return v4d::ok_status();
    }
    for (uint32_t c = 0; c < 8; ++c) {
      const OctantKey child = child_of(node, c);
      if (forest_.contains(child)) V4D_RETURN_IF_ERROR(walk(child));
    }
    return v4d::ok_status();
  }

  bool meets_bound(const Box& box) const {
    // The NED test is written so that a NaN fails it; then only the same bits meet it.
    if (ned_ > 0) return box_ned(decoded_, next_, box) <= ned_ || same_bits(decoded_, next_, box);
    return within(decoded_, next_, box, max_error_);
  }

  v4d::Status change(Change c) {
    V4D_RETURN_IF_ERROR(state_.apply(c));
    if (c.pseudo_empty) {
      Leaf background;
      background.key = c.key;
      background.value = state_.background();
      paint_leaf(forest_, background, decoded_);
    } else {
      paint_leaf(forest_, c.leaf, decoded_);
    }
    changes_.push_back(std::move(c));
    return v4d::ok_status();
  }

  const std::vector<Leaf>& llo_;
  const v4d::Volume& next_;
  double max_error_, ned_;
  WorkingTree& state_;
  v4d::Volume& decoded_;
  const Forest& forest_;
  std::vector<uint64_t> orders_;
  std::vector<Change> changes_;
};

}  // namespace

double box_ned(const v4d::Volume& a, const v4d::Volume& b, const Box& box) {
  double sse = 0;
  v4d::visit_voxel_type(a.type(), [&](auto tag) {
    using T = decltype(tag);
    auto va = a.voxels<T>();
    auto vb = b.voxels<T>();
    for_each_row(a.dims(), box, [&](uint64_t i) {
      for (uint32_t x = 0; x < box.extent.x; ++x) {
        const double e = static_cast<double>(va[i + x]) - static_cast<double>(vb[i + x]);
        sse += e * e;
      }
      return true;
    });
  });
  return std::sqrt(sse) / static_cast<double>(box.voxel_count());
}

v4d::Result<std::vector<Change>> diff_llo(const std::vector<Leaf>& llo, const v4d::Volume& next, double max_error,
                                          WorkingTree& state, v4d::Volume& decoded, double ned) {
  V4D_RETURN_ERROR_IF(next.dims() != state.forest().dims() || decoded.dims() != next.dims() ||
                          next.type() != state.type() || decoded.type() != next.type(),
                      ErrorCode::kInvalidArgument, "volumes do not match the working tree");
  return Differ(llo, next, max_error, ned, state, decoded).run();
}

}  // namespace dllo
