// The decoder's working octree and closed-loop differencing (dLLO).
//
// A decoder holds one working tree: the leaves of the step it decoded last. A dLLO is a list of
// changes to it; each names a node and either replaces what lies there by a new leaf or, as a
// *pseudo-empty* node, removes it (the region becomes background). Unchanged regions cost
// nothing. The thesis compared each step with the previous *original* step, so accepted small
// changes could add up along a run; here the encoder compares each step with what the decoder
// will actually hold, so every decoded voxel of every step stays within the bound of its input.
#ifndef V4D_DLLO_WORKING_TREE_H_
#define V4D_DLLO_WORKING_TREE_H_

#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "dllo/forest.h"
#include "dllo/llo.h"
#include "v4d/status.h"
#include "v4d/volume.h"

namespace dllo {

struct Change {
  OctantKey key;
  bool pseudo_empty = false;
  Leaf leaf;  // !pseudo_empty: the new leaf, leaf.key == key
};

class WorkingTree {
 public:
  WorkingTree(const Forest& forest, v4d::VoxelType type, double background);

  // Starts over from a key frame (a whole LLO, in any order).
  v4d::Status reset(std::vector<Leaf> leaves);
  // Removes every leaf, keeping their voxel memory for take_buffer: a reader about to decode a
  // key frame decodes it into the memory of the tree it replaces.
  void clear();
  // Applies one change: a leaf covering the node from above is split down to it, every leaf
  // inside the node is removed, and the new leaf (if any) is inserted. Rejects a key outside the
  // forest, and a voxel leaf that is not at the minimum size or does not hold its box's voxels.
  v4d::Status apply(const Change& change);
  // The same, moving the new leaf's voxels into the tree instead of copying them.
  v4d::Status apply(Change&& change);

  // Whether any leaf lies inside the node or covers it from above (precondition: the forest
  // contains the key).
  bool occupied(const OctantKey& key) const;
  // Leaves by Forest::order.
  const std::map<uint64_t, Leaf>& leaves() const { return leaves_; }
  v4d::Status reconstruct(v4d::Volume& out) const;
  // Rewrites only the nodes `changed` in `out`, which holds the volume of an earlier state of
  // this tree: every voxel that differs from it must lie in one of them (the changes applied
  // since, in any order). Each node is filled with the background and painted with the leaves
  // inside it and the one covering it from above. Precondition: out is of the forest's dims and
  // the tree's type, and the forest contains every key.
  void reconstruct_over(v4d::Volume& out, std::span<const OctantKey> changed) const;
  const Forest& forest() const { return forest_; }
  v4d::VoxelType type() const { return type_; }
  double background() const { return background_; }
  // Memory for a new leaf's voxels, `bytes` long, with unspecified contents: that of a voxel leaf
  // this tree removed, where it kept one (up to kSpareBytes of them). A reader that decodes each
  // step's leaves into it writes into memory already faulted in, not into fresh pages.
  std::vector<uint8_t> take_buffer(size_t bytes);
  // Moves out the voxels of the voxel leaf whose key is exactly `key` (none: empty), leaving it
  // without them: only for a reader about to clear() the tree, whose key frame repeats the leaf.
  std::vector<uint8_t> take_voxels(const OctantKey& key);
  static constexpr uint64_t kSpareBytes = uint64_t{64} << 20;

 private:
  v4d::Status check(const Leaf& leaf) const;
  void split_ancestor(const OctantKey& key);
  void keep_buffer(Leaf& leaf);

  Forest forest_;
  v4d::VoxelType type_;
  double background_;
  std::map<uint64_t, Leaf> leaves_;
  std::vector<std::vector<uint8_t>> spare_;  // the voxel memory of removed leaves (take_buffer)
  uint64_t spare_bytes_ = 0;
};

// Closed-loop differencing. `next` is the step's input volume and `llo` = build_llo(next, ...)
// with the same bound. Returns the changes that bring the decoder from `state` (what it holds
// now; `decoded` is its reconstruction, kept by the encoder) to within `max_error` of `next` at
// every voxel (bit-identical when 0), and applies them to both. Regions of `llo` whose decoded
// voxels already meet the bound are cropped: they cost nothing. With `ned` > 0 the bound is the
// thesis's NED instead, per octant: a leaf of `llo` (or a white node) is cropped when
// sqrt(Σ (decoded − next)²) / n ≤ ned over its n voxels.
v4d::Result<std::vector<Change>> diff_llo(const std::vector<Leaf>& llo, const v4d::Volume& next, double max_error,
                                          WorkingTree& state, v4d::Volume& decoded, double ned = 0);

// sqrt(Σ (a − b)²) / n over the n voxels of `box` (volumes of one shape and type).
double box_ned(const v4d::Volume& a, const v4d::Volume& b, const Box& box);

}  // namespace dllo

#endif  // V4D_DLLO_WORKING_TREE_H_
