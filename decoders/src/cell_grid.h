// The min–max grid for empty-space skipping: the volume's voxel ownership regions in cells of
// kCellEdge³ voxels, each with the minimum and maximum of every voxel a sample owned by the cell
// can read — its voxels grown by the interpolation and gradient stencil and a rounding margin
// (kReach voxels),
// clamped to the volume. So a cell whose [min, max] the TF maps to opacity 0 holds only
// transparent samples, and a cell whose min equals its max holds only samples of that value with
// zero gradient: both exact, not estimates.
#ifndef RENDER_SRC_CELL_GRID_H_
#define RENDER_SRC_CELL_GRID_H_

#include <cstdint>
#include <vector>

#include "render/brick_frame.h"
#include "v4d/byte_buffer.h"
#include "v4d/thread_pool.h"
#include "v4d/volume.h"

namespace render::internal {

inline constexpr uint32_t kCellShift = 3;
inline constexpr uint32_t kCellEdge = 1u << kCellShift;
inline constexpr uint32_t kStencilReach = 2;  // a sample owned by voxel v reads v − 2 .. v + 2
// Runs of samples are cut where the ray crosses a cell or block face, in floating point, so a
// sample within rounding distance of a face may be counted in the cell beside its owner's: one
// more voxel of margin keeps skipping and reuse exact for it.
inline constexpr uint32_t kAttributionSlack = 1;
inline constexpr uint32_t kReach = kStencilReach + kAttributionSlack;

// Marks, in `mark` (x fastest over a grid of `grid` cells of `edge` voxels), every cell that holds
// a voxel of `box` grown by `reach` voxels on every side. Empty boxes mark nothing.
void mark_touched(const VoxelBox& box, uint32_t reach, uint32_t edge, v4d::Dims grid, std::vector<uint8_t>& mark);
// Marks, in `mark` (over a grid of `cells` min–max cells), every cell whose data (min, max, mean,
// variance, and so its class) depend on a voxel of `box`: a cell reads the voxels within one 4³
// sub-cell edge of its own (cell_grid.cc), which holds every voxel its samples read (kReach).
void mark_dependent_cells(const VoxelBox& box, v4d::Dims cells, std::vector<uint8_t>& mark);
// Whether `changed` covers at least a quarter of the volume's voxels: then one pass over
// everything beats many small updates.
bool mostly_changed(const std::vector<VoxelBox>& changed, const v4d::Volume& volume);

class CellGrid {
 public:
  // Computes every cell of `volume`.
  void build(const v4d::Volume& volume, v4d::ThreadPool& pool);
  // Recomputes the cells that can read a voxel of `changed` (after those voxels changed).
  void update(const v4d::Volume& volume, const std::vector<VoxelBox>& changed, v4d::ThreadPool& pool);

  v4d::Dims cells() const { return cells_; }
  uint64_t index(uint32_t cx, uint32_t cy, uint32_t cz) const { return (uint64_t{cz} * cells_.y + cy) * cells_.x + cx; }
  float min(uint64_t i) const { return min_[i]; }
  float max(uint64_t i) const { return max_[i]; }
  // Mean and variance of the cell's own voxels (no stencil margin), for adaptive rendering.
  float mean(uint64_t i) const { return mean_[i]; }
  float variance(uint64_t i) const { return variance_[i]; }
  uint64_t size() const { return min_.size(); }

 private:
  void compute_sub(const v4d::Volume& volume, uint64_t sub);
  void compute_cell(uint64_t cell);

  v4d::Dims dims_{0, 0, 0}, cells_{0, 0, 0}, subs_{0, 0, 0};
  // Left unwritten when sized (build writes every entry, on the pool's threads): zeroing them
  // first would fault in their fresh pages on one thread.
  template <class T>
  using Array = std::vector<T, v4d::DefaultInitAllocator<T>>;
  Array<float> sub_min_, sub_max_;  // raw, per 4³ sub-cell
  Array<double> sub_sum_, sub_sum_sq_;
  Array<float> min_, max_, mean_, variance_;
  // update's marks and lists, kept so that an update allocates (and faults in) no new memory.
  std::vector<uint8_t> sub_mark_, cell_mark_;
  std::vector<uint64_t> marked_subs_, marked_cells_;
};

}  // namespace render::internal

#endif  // RENDER_SRC_CELL_GRID_H_
