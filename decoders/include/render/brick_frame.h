// What a renderer consumes per time step: a *brick frame*. Both format readers produce one
// (render/brick_source.h): the decoded step as a dense volume (voxel access with any neighbour a
// renderer needs for interpolation and gradients), its non-empty bricks (MVD blocks, DLLO leaf
// octants) with their homogeneous value when they have one, and which regions changed since the
// previous frame, so a renderer can re-render only those and reuse the rest.
#ifndef RENDER_BRICK_FRAME_H_
#define RENDER_BRICK_FRAME_H_

#include <cstdint>
#include <vector>

#include "v4d/volume.h"

namespace render {

// A box of voxels: [origin, origin + extent) per axis.
struct VoxelBox {
  v4d::Dims origin{0, 0, 0};
  v4d::Dims extent{0, 0, 0};
  friend bool operator==(const VoxelBox&, const VoxelBox&) = default;
};

enum class BrickKind : uint8_t { kHomogeneous = 1, kVoxels = 2 };

struct Brick {
  VoxelBox box;
  BrickKind kind = BrickKind::kVoxels;
  double value = 0;      // kHomogeneous: every voxel's value (stored units)
  bool changed = true;   // its voxels may differ from the previous frame's
};

struct BrickFrame {
  const v4d::VolumeInfo* info = nullptr;  // geometry of every step
  uint32_t step = 0;
  // The whole step, decoded: voxels outside every brick hold `background`.
  const v4d::Volume* volume = nullptr;
  double background = 0;
  std::vector<Brick> bricks;  // the non-empty bricks, disjoint
  // true: nothing may be reused from the previous frame (first frame, after a seek, a key frame
  // of a new GOV whose changes are not tracked). Otherwise `changed` lists every region whose
  // voxels may differ from the previous frame's, bricks that became empty included.
  bool all_changed = true;
  std::vector<VoxelBox> changed;
};

// The voxels of `box` grown by `apron` voxels on every side, as float, with indices clamped to the
// volume (clamp to edge, as spec/rendering.md interpolates): for renderers that process a brick on
// its own. x fastest; the result holds (extent + 2·apron) per axis.
std::vector<float> brick_voxels_with_apron(const BrickFrame& frame, const VoxelBox& box, uint32_t apron);

}  // namespace render

#endif  // RENDER_BRICK_FRAME_H_
