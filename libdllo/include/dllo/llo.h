// Linear level octrees (LLO): a volume as the leaf octants of its forest (dllo/forest.h).
//
// Built bottom-up as in the thesis (figure 3.2): leaves start at the minimum leaf size; eight
// siblings merge while they and their parent are homogeneous, the parent's statistics coming from
// the children's (each voxel is read once). Homogeneous here is a guarantee, not an estimate:
// every voxel of a homogeneous leaf is within `max_error` of its stored value (exactly equal when
// 0), and the voxels' variance is at most ν, the thesis's threshold. Homogeneous leaves whose
// value is the background are *white* and not stored. Leaves that are not homogeneous are at the
// minimum size and keep their voxels.
#ifndef V4D_DLLO_LLO_H_
#define V4D_DLLO_LLO_H_

#include <cstdint>
#include <limits>
#include <vector>

#include "dllo/forest.h"
#include "v4d/status.h"
#include "v4d/thread_pool.h"
#include "v4d/volume.h"

namespace dllo {

enum class LeafKind : uint8_t { kHomogeneous = 1, kVoxels = 2 };

struct Leaf {
  OctantKey key;
  LeafKind kind = LeafKind::kHomogeneous;
  double value = 0;               // kHomogeneous: what every voxel decodes to (a voxel value)
  double mean = 0, variance = 0;  // of the input voxels in the leaf's box
  std::vector<uint8_t> voxels;    // kVoxels: the box's voxels as stored, x fastest
};

struct BuildOptions {
  double max_error = 0;  // ≥ 0, stored units; 0 = homogeneous means bit-identical voxels
  // > 0: the thesis's NED decides instead of max_error: a leaf is homogeneous when
  // sqrt(Σ (v − value)²) / n ≤ ned over its n voxels.
  double ned = 0;
  double variance_threshold = std::numeric_limits<double>::infinity();  // ν
  double background = 0;  // a voxel value; homogeneous leaves of exactly this value are white
};

// The leaves of `volume` (dims must be the forest's), in forest order (Forest::order).
v4d::Result<std::vector<Leaf>> build_llo(const v4d::Volume& volume, const Forest& forest, const BuildOptions& options,
                                         v4d::ThreadPool* pool = nullptr);

// Writes `leaves` into `out` (reshaped to the forest's dims and `type`); voxels no leaf covers
// take the background value.
v4d::Status reconstruct_llo(const Forest& forest, v4d::VoxelType type, const std::vector<Leaf>& leaves,
                            double background, v4d::Volume& out);

// Writes one leaf's voxels into `out` (of the forest's dims).
void paint_leaf(const Forest& forest, const Leaf& leaf, v4d::Volume& out);

// The voxels of `box` in `volume`, x fastest.
std::vector<uint8_t> box_voxels(const v4d::Volume& volume, const Box& box);

// `volume` as voxel leaves of the minimum size, every one of them, in forest order (a DLLO
// dense step). Mean and variance are left 0.
std::vector<Leaf> dense_llo(const v4d::Volume& volume, const Forest& forest);

}  // namespace dllo

#endif  // V4D_DLLO_LLO_H_
