// Runs of samples longer than a min–max cell. A ray's samples are marched in runs, one class per
// run (sample, skip, or composite in closed form); cut per 8³ cell, a diagonal ray starts a new
// run every few samples, and four rays in lock-step stop for whichever of them does (the regular
// ray-caster did so every 1.5 samples on the 256³ vessels). Groups of 2×2×2 cells (16³ voxels),
// and groups of those (32³), whose cells are all sample cells or all transparent take their
// samples, or skip them, as one run: the same samples as cell by cell.
#ifndef RENDER_SRC_CELL_GROUPS_H_
#define RENDER_SRC_CELL_GROUPS_H_

#include <cstdint>
#include <vector>

#include "cell_grid.h"
#include "v4d/volume.h"

namespace render::internal {

enum CellClass : uint8_t { kSampleCell = 0, kTransparentCell = 1, kConstantCell = 2, kMixedGroup = 3 };

class CellGroups {
 public:
  static constexpr int kLevels = 2;  // groups of 16³ and 32³ voxels

  // From the class of every cell of a grid of `cells`.
  void build(const std::vector<uint8_t>& cell_class, v4d::Dims cells);

  // The class every cell of the level-`level` group (1..kLevels) around voxel o shares (sample
  // or transparent), or kMixedGroup. o must lie in the grid's voxels (owners are clamped to the
  // volume).
  uint8_t kind(int level, const int32_t o[3]) const {
    const uint32_t shift = kCellShift + static_cast<uint32_t>(level);
    const v4d::Dims& d = dims_[level - 1];
    return kinds_[level - 1][(uint64_t(uint32_t(o[2]) >> shift) * d.y + (uint32_t(o[1]) >> shift)) * d.x + (uint32_t(o[0]) >> shift)];
  }

 private:
  v4d::Dims dims_[kLevels]{};
  std::vector<uint8_t> kinds_[kLevels];
};

}  // namespace render::internal

#endif  // RENDER_SRC_CELL_GROUPS_H_
