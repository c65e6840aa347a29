// What a frame's changes leave to re-render when the partial images of the frame before are
// reused (ray_caster.cc): the index-space regions where a sample can come out otherwise than in
// the frame before, per render block those its segments can reach, and the pixels whose rays can
// cross one.
//
// A sample is computed from the voxels within the stencil's reach of it, and taken, skipped or
// composited in closed form by its min–max cell's class. So a sample can change only near a
// changed voxel (within kStencilReach and a half) or inside a cell whose class or closed-form
// value changed, and a segment none of whose samples lies in such a region composites exactly
// what it did in the frame before: it is reused even inside a block that holds a change. A ray
// crossing a block beside a thin vessel is cast again only where it passes the vessel, not
// wherever it crosses the block.
#ifndef RENDER_SRC_DIRTY_REGION_H_
#define RENDER_SRC_DIRTY_REGION_H_

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "render/brick_frame.h"
#include "render/camera.h"

namespace render::internal {

// The pixels (x0, y0, x1, y1 inclusive; clipped to the image, maybe empty) whose rays can cross the
// index-space box [lo, hi]: the bounding rectangle of its projected corners, one pixel wider.
// nullopt when a corner is behind a perspective eye (then any pixel can).
std::optional<std::array<int64_t, 4>> footprint(const RayGeometry& g, const double lo[3], const double hi[3]);

class DirtyRegion {
 public:
  // Every segment of every block is dirty (a frame rendered afresh).
  void set_all(uint64_t block_count);
  // The regions of `changed` (voxel boxes, each grown by the stencil's reach) and of the cells
  // marked in `cells_changed` (over the min–max grid of a volume of `dims`; may be empty), for
  // render blocks of `edge` voxels.
  // segment_dirty() needs place_segments() after it: a frame that marches whole rays asks only
  // which blocks and pixels the regions reach.
  void build(const std::vector<VoxelBox>& changed, const std::vector<uint8_t>& cells_changed, v4d::Dims dims, uint32_t edge);
  // Gives each block the regions its segments are tested against (segment_dirty).
  void place_segments();

  bool all() const { return all_; }
  uint64_t dirty_blocks() const;
  bool block_dirty(uint64_t block) const { return all_ || begin_[block] != begin_[block + 1]; }
  // Whether a sample of n0..n1 of `ray`, a segment the block walk gave `block`, can lie in a dirty
  // region (then the segment is composited again).
  bool segment_dirty(uint64_t block, const RayGeometry::Ray& ray, int32_t n0, int32_t n1) const {
    if (all_ || !placed_) return true;  // not placed: every segment counts as dirty
    const uint32_t first = begin_[block], last = begin_[block + 1];
    if (first == last) return false;
    return crosses(first, last, RayGeometry::sample_point(ray, n0), RayGeometry::sample_point(ray, n1));
  }
  // Sets dirty_pixel (width per row) for every pixel whose ray can cross a dirty region, and
  // returns how many were not set before. With last_sample (one per pixel), also sets each such
  // pixel's entry to a sample index past which its ray meets no region: a segment that starts
  // beyond it is clean, whatever block it is in. With first_sample, likewise to a sample index
  // before which its ray meets no region: a segment that ends before it is clean. Perspective
  // views leave that at INT32_MIN (the nearest point of a box to the eye need not be a corner,
  // and no cheap bound is tight enough to pay). Pixels already set keep the wider bounds of
  // theirs and these; the entries of pixels left unset are not touched (so the bounds need no
  // filling beforehand where dirty_pixel starts clear).
  uint64_t mark_pixels(const RayGeometry& geometry, uint32_t width, std::vector<uint8_t>& dirty_pixel,
                       std::vector<int32_t>* last_sample = nullptr, std::vector<int32_t>* first_sample = nullptr) const;
  // The same for every pixel whose ray can cross a block with a region: what decides whether
  // reuse pays (ray_caster.cc). Stops once more than `enough` are marked (then not all are):
  // where noise changes every block, the decision is made after a fraction of their footprints.
  uint64_t mark_block_pixels(const RayGeometry& geometry, uint32_t width, std::vector<uint8_t>& pixels,
                             uint64_t enough = std::numeric_limits<uint64_t>::max()) const;

 private:
  struct Box {
    float lo[3], hi[3];
  };
  // kGroup boxes, axis by axis, for crosses() to test together in SSE lanes.
  static constexpr int kGroup = 4;
  struct alignas(16) BoxGroup {
    float lo[3][kGroup], hi[3][kGroup];
  };
  static constexpr float kNowhere = 1e30f;  // where padding boxes lie
  bool crosses(uint32_t first, uint32_t last, const std::array<float, 3>& p0, const std::array<float, 3>& p1) const;
  template <class Visit>
  void for_each_block(const Box& b, Visit&& visit) const;
  // Sets `pixels` in the footprint of the index-space box [lo, hi] clipped to the volume's domain
  // (and the bounds, as mark_pixels); returns how many were not set before. The footprint is the
  // pixels whose centres lie on the box's projected outline (`outline`) or near its bounding
  // rectangle.
  uint64_t mark_footprint(const RayGeometry& geometry, uint32_t width, const double lo[3], const double hi[3], std::vector<uint8_t>& pixels,
                          std::vector<int32_t>* last_sample, std::vector<int32_t>* first_sample, bool outline) const;

  bool all_ = true;
  bool placed_ = false;  // place_segments() ran since build()
  v4d::Dims dims_{0, 0, 0}, blocks_{0, 0, 0};
  uint32_t edge_ = 0;
  std::vector<uint32_t> begin_;   // per block (+1): its groups in groups_
  std::vector<BoxGroup> groups_;  // by block: the regions its samples can fall in
  std::vector<uint32_t> filled_;  // build's count of boxes per block (kept for its memory)
  std::vector<Box> regions_;      // every region once (for the pixels)
  std::vector<VoxelBox> runs_;    // build's merged boxes (kept for their memory)
};

}  // namespace render::internal

#endif  // RENDER_SRC_DIRTY_REGION_H_
