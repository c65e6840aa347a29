#include "cell_groups.h"

#include <gtest/gtest.h>

namespace render::internal {
namespace {

// A grid of 5×3×2 cells (odd sizes: the groups at the far faces have fewer members).
TEST(CellGroups, GroupsShareTheirCellsClassOrAreMixed) {
  const v4d::Dims cells{5, 3, 2};
  std::vector<uint8_t> cls(cells.voxel_count(), kSampleCell);
  auto at = [&](uint32_t x, uint32_t y, uint32_t z) -> uint8_t& { return cls[(uint64_t{z} * cells.y + y) * cells.x + x]; };
  // Cells x 2..3 transparent; x 4 (the last column, a group of its own along x) transparent
  // except one constant cell.
  for (uint32_t z = 0; z < 2; ++z)
    for (uint32_t y = 0; y < 3; ++y) at(2, y, z) = at(3, y, z) = at(4, y, z) = kTransparentCell;
  at(4, 2, 1) = kConstantCell;
  CellGroups groups;
  groups.build(cls, cells);
  auto kind = [&](int level, int32_t x, int32_t y, int32_t z) {
    const int32_t o[3] = {x, y, z};
    return groups.kind(level, o);
  };
  // Level 1 (16³ voxels): group (0, 0, 0) is all sample, (1, 0, 0) all transparent.
  EXPECT_EQ(kind(1, 0, 0, 0), kSampleCell);
  EXPECT_EQ(kind(1, 15, 15, 15), kSampleCell);
  EXPECT_EQ(kind(1, 16, 0, 0), kTransparentCell);
  EXPECT_EQ(kind(1, 31, 15, 15), kTransparentCell);
  // Group (0, 1, 0) holds only the cells y = 2: sample.
  EXPECT_EQ(kind(1, 0, 16, 0), kSampleCell);
  // Group (2, 0, 0) holds only cells x = 4, y 0..1: transparent; group (2, 1, 0) holds the
  // constant cell: mixed.
  EXPECT_EQ(kind(1, 32, 0, 0), kTransparentCell);
  EXPECT_EQ(kind(1, 32, 16, 8), kMixedGroup);
  // Level 2 (32³ voxels): group (0, 0, 0) has sample and transparent members.
  EXPECT_EQ(kind(2, 0, 0, 0), kMixedGroup);
  // Group (1, 0, 0) holds level-1 groups (2, 0, 0) and (2, 1, 0): mixed.
  EXPECT_EQ(kind(2, 32, 0, 0), kMixedGroup);
  at(4, 2, 1) = kTransparentCell;
  groups.build(cls, cells);
  EXPECT_EQ(kind(2, 32, 0, 0), kTransparentCell);
  EXPECT_EQ(kind(2, 39, 23, 15), kTransparentCell);  // the grid's last voxel
}

}  // namespace
}  // namespace render::internal
