// The geometry of a DLLO volume: a forest of cubic root octants and the code keys of their nodes.
//
// The thesis padded every volume to one power-of-two cube (a 256×256×12 volume became 256³). Here
// the volume is tiled by roots of edge 2^root_level; roots at the far faces are clipped to the
// volume, never padded, so a node's box is its cube intersected with the volume. A node at depth
// d of its root has edge 2^(root_level − d); its children at depth d + 1 are (2x+i, 2y+j, 2z+k).
#ifndef V4D_DLLO_FOREST_H_
#define V4D_DLLO_FOREST_H_

#include <cstdint>

#include "v4d/status.h"
#include "v4d/volume.h"

namespace dllo {

// A node: its root (index in x-fastest order over the grid of roots), its depth below the root
// and its coordinates at that depth, 0 .. 2^depth − 1 each.
struct OctantKey {
  uint32_t root = 0;
  uint8_t depth = 0;
  uint32_t x = 0, y = 0, z = 0;
  friend bool operator==(const OctantKey&, const OctantKey&) = default;
};

// Child i (0..7: bit 0 x, bit 1 y, bit 2 z) of a node.
inline OctantKey child_of(const OctantKey& k, uint32_t i) {
  return {k.root, static_cast<uint8_t>(k.depth + 1), 2 * k.x + (i & 1), 2 * k.y + ((i >> 1) & 1), 2 * k.z + (i >> 2)};
}

// A node's voxels: origin and extent in the volume (the cube clipped to the volume).
struct Box {
  v4d::Dims origin;
  v4d::Dims extent;
  uint64_t voxel_count() const { return extent.voxel_count(); }
};

// Calls row(i) for each x-row of `box` in a volume of `dims`, z then y, with i the linear index of
// the row's first voxel (the row holds box.extent.x voxels); stops early if row returns false.
template <class Row>
bool for_each_row(v4d::Dims dims, const Box& box, Row&& row) {
  for (uint32_t z = 0; z < box.extent.z; ++z) {
    for (uint32_t y = 0; y < box.extent.y; ++y) {
      if (!row((uint64_t{box.origin.z + z} * dims.y + (box.origin.y + y)) * dims.x + box.origin.x)) return false;
    }
  }
  return true;
}

class Forest {
 public:
  // Checks: dims ≥ 1; min_leaf_level ≤ root_level ≤ 10 (roots of at most 1024³, at most ten
  // levels of 3-bit Morton digits in a key).
  static v4d::Result<Forest> make(v4d::Dims dims, uint8_t root_level, uint8_t min_leaf_level);

  v4d::Dims dims() const { return dims_; }
  uint8_t root_level() const { return root_level_; }
  uint8_t min_leaf_level() const { return min_leaf_level_; }
  uint8_t max_depth() const { return static_cast<uint8_t>(root_level_ - min_leaf_level_); }
  uint32_t root_edge() const { return 1u << root_level_; }
  v4d::Dims root_grid() const { return grid_; }
  uint32_t root_count() const { return grid_.x * grid_.y * grid_.z; }

  uint32_t edge(uint8_t depth) const { return 1u << (root_level_ - depth); }
  // Whether the key names a node of this forest whose cube meets the volume.
  bool contains(const OctantKey& k) const;
  Box box(const OctantKey& k) const;  // precondition: contains(k)

  // The position of a node's first voxel in the forest's order: root, then the Morton code (z,
  // y, x bits interleaved, most significant first) of the node's corner at the deepest level. A
  // node covers the orders [order, order + span(depth)).
  uint64_t order(const OctantKey& k) const;
  uint64_t span(uint8_t depth) const { return uint64_t{1} << (3 * (max_depth() - depth)); }

 private:
  v4d::Dims origin(const OctantKey& k) const;  // of the node's cube, in voxels

  v4d::Dims dims_, grid_;
  uint8_t root_level_ = 0, min_leaf_level_ = 0;
};

}  // namespace dllo

#endif  // V4D_DLLO_FOREST_H_
