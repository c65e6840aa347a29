#include "dllo/traversal.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace dllo {
namespace {

constexpr std::array<std::array<uint8_t, 8>, 8> make_orders() {
  std::array<std::array<uint8_t, 8>, 8> orders{};
  for (uint8_t f = 0; f < 8; ++f) {
    for (uint8_t c = 0; c < 8; ++c) orders[f][c] = static_cast<uint8_t>(c ^ f);
  }
  return orders;
}

constexpr std::array<std::array<uint8_t, 8>, 8> kOrders = make_orders();

class Walker {
 public:
  Walker(const Forest& forest, const std::map<uint64_t, Leaf>& leaves, const View& view, std::vector<const Leaf*>& out)
      : forest_(forest), leaves_(leaves), view_(view), out_(out), parallel_flips_(flips_of_direction(view.direction)) {}

  void walk(const OctantKey& node) {
    const uint64_t o = forest_.order(node), end = o + forest_.span(node.depth);
    auto it = leaves_.lower_bound(o);
    if (it == leaves_.end() || it->first >= end) return;  // nothing here
    if (it->first == o && it->second.key.depth == node.depth) {
      out_.push_back(&it->second);
      return;
    }
    for (uint8_t c : child_order(flips_at(node))) {
      const OctantKey child = child_of(node, c);
      if (forest_.contains(child)) walk(child);
    }
  }

 private:
  AxisFlips flips_at(const OctantKey& node) const {
    if (!view_.perspective) return parallel_flips_;
    const Box b = forest_.box(node);
    const double edge = forest_.edge(node.depth);
    const uint32_t origin[3] = {b.origin.x, b.origin.y, b.origin.z};
    const uint32_t extent[3] = {b.extent.x, b.extent.y, b.extent.z};
    AxisFlips flips = 0;
    for (int a = 0; a < 3; ++a) {
      // Voxel centres are at integers: the box spans [origin − ½, origin + extent − ½].
      const double lo = origin[a] - 0.5, hi = origin[a] + extent[a] - 0.5, e = view_.eye[a];
      bool flip;
      if (e < lo) flip = false;        // the eye is below the box: the low side is in front
      else if (e > hi) flip = true;    // above it
      else flip = origin[a] + edge / 2 - 0.5 < e;  // straddling: the vector from the eye to the centre
      if (flip) flips |= static_cast<AxisFlips>(1u << a);
    }
    return flips;
  }

  const Forest& forest_;
  const std::map<uint64_t, Leaf>& leaves_;
  const View& view_;
  std::vector<const Leaf*>& out_;
  AxisFlips parallel_flips_;
};

}  // namespace

const std::array<uint8_t, 8>& child_order(AxisFlips flips) { return kOrders[flips & 7]; }

AxisFlips flips_of_direction(const std::array<double, 3>& direction) {
  AxisFlips f = 0;
  for (int a = 0; a < 3; ++a) {
    if (direction[a] < 0) f |= static_cast<AxisFlips>(1u << a);
  }
  return f;
}

std::vector<const Leaf*> front_to_back(const Forest& forest, const std::map<uint64_t, Leaf>& leaves, const View& view) {
  // Roots: a ray crosses the grid of roots moving away from the eye along every axis, so a root
  // can hide only roots at least as many cells further along each axis; sorting by the sum of
  // those distances (from the eye's cell, or from the near face for a parallel view) puts every
  // root before those it can hide.
  const v4d::Dims g = forest.root_grid();
  const uint32_t grid[3] = {g.x, g.y, g.z};
  const double cell = forest.root_edge();
  const AxisFlips flips = flips_of_direction(view.direction);
  std::vector<std::pair<int64_t, uint32_t>> roots;
  roots.reserve(forest.root_count());
  for (uint32_t r = 0; r < forest.root_count(); ++r) {
    const uint32_t at[3] = {r % g.x, (r / g.x) % g.y, r / (g.x * g.y)};
    int64_t distance = 0;
    for (int a = 0; a < 3; ++a) {
      if (view.perspective) {
        const double eye_cell = std::clamp(std::floor((view.eye[a] + 0.5) / cell), 0.0, double(grid[a] - 1));
        distance += std::llabs(static_cast<int64_t>(at[a]) - static_cast<int64_t>(eye_cell));
      } else {
        distance += (flips >> a & 1) ? grid[a] - 1 - at[a] : at[a];
      }
    }
    roots.emplace_back(distance, r);
  }
  std::sort(roots.begin(), roots.end());
  std::vector<const Leaf*> out;
  out.reserve(leaves.size());
  Walker walker(forest, leaves, view, out);
  for (const auto& [distance, r] : roots) walker.walk({r, 0, 0, 0, 0});
  return out;
}

}  // namespace dllo
