#include "cell_groups.h"

#include <algorithm>

namespace render::internal {
namespace {

// Each group's class from the 2×2×2 members below it (fewer at the grid's far faces): theirs where
// they all share one that groups (sample or transparent), else kMixedGroup.
v4d::Dims group_up(const std::vector<uint8_t>& below, v4d::Dims d, std::vector<uint8_t>& above) {
  const v4d::Dims up{(d.x + 1) / 2, (d.y + 1) / 2, (d.z + 1) / 2};
  above.assign(up.voxel_count(), kMixedGroup);
  for (uint32_t z = 0; z < up.z; ++z) {
    for (uint32_t y = 0; y < up.y; ++y) {
      for (uint32_t x = 0; x < up.x; ++x) {
        const uint8_t first = below[(uint64_t{2 * z} * d.y + 2 * y) * d.x + 2 * x];
        bool same = first == kSampleCell || first == kTransparentCell;
        for (uint32_t k = 2 * z; same && k < std::min(2 * z + 2, d.z); ++k)
          for (uint32_t j = 2 * y; same && j < std::min(2 * y + 2, d.y); ++j)
            for (uint32_t i = 2 * x; same && i < std::min(2 * x + 2, d.x); ++i) same = below[(uint64_t{k} * d.y + j) * d.x + i] == first;
        if (same) above[(uint64_t{z} * up.y + y) * up.x + x] = first;
      }
    }
  }
  return up;
}

}  // namespace

void CellGroups::build(const std::vector<uint8_t>& cell_class, v4d::Dims cells) {
  const std::vector<uint8_t>* below = &cell_class;
  v4d::Dims d = cells;
  for (int level = 0; level < kLevels; ++level) {
    d = group_up(*below, d, kinds_[level]);
    dims_[level] = d;
    below = &kinds_[level];
  }
}

}  // namespace render::internal
