// The block-wise renderer's walk along a ray through its render blocks, one segment per block
// crossed (ray_caster.cc): each segment is where kept partials are stored and dirty regions
// tested, so every walk of a ray must cut it at the same samples.
#ifndef RENDER_SRC_BLOCK_WALK_H_
#define RENDER_SRC_BLOCK_WALK_H_

#include <algorithm>
#include <cstdint>
#include <limits>

#include "ray_march.h"
#include "render/camera.h"

namespace render::internal {

// A segment of a ray: the render block it lies in, and the first sample past it.
struct BlockRun {
  uint64_t block;
  int32_t end;
};
// The render blocks of a volume.
struct BlockLattice {
  uint32_t edge;
  v4d::Dims blocks;
  int32_t last[3];  // the last voxel index per axis
};

// Walks a ray's render blocks front to back, one segment at a time. The first block is the one
// that owns the first sample's point (spec §1); from there the walk steps across the face the ray
// leaves by. Where the ray crosses a face is computed once per face, in double as run_end does
// (the first sample past it), rather than all three faces for every segment: this runs for every
// segment of every ray cast again. Rounding may count a sample within rounding distance of a face
// to either block; the dirty regions allow for that (dirty_region.h).
class BlockWalk {
 public:
  void start(const RayGeometry::Ray& ray, int32_t n, const BlockLattice& lattice) {
    const auto q = RayGeometry::sample_point(ray, n);
    lattice_ = &lattice;
    last_ = ray.last;
    n_ = n;
    const uint32_t count[3] = {lattice.blocks.x, lattice.blocks.y, lattice.blocks.z};
    for (int a = 0; a < 3; ++a) {
      const int32_t o = std::clamp(owner(q[a]), 0, lattice.last[a]);
      block_[a] = static_cast<uint32_t>(o) / lattice.edge;
      count_[a] = count[a];
      origin_[a] = ray.origin[a];
      step_[a] = ray.step[a];
      exit_[a] = exit_sample(a);
    }
  }
  // The segment from where the last one ended (from start's sample, first); then steps past it.
  BlockRun next() {
    const int64_t end = std::max<int64_t>(std::min({exit_[0], exit_[1], exit_[2], int64_t{last_} + 1}), int64_t{n_} + 1);
    const BlockRun run{(uint64_t{block_[2]} * lattice_->blocks.y + block_[1]) * lattice_->blocks.x + block_[0], static_cast<int32_t>(end)};
    n_ = static_cast<int32_t>(end);
    for (int a = 0; a < 3; ++a) {
      while (exit_[a] <= end) {
        block_[a] = step_[a] > 0 ? block_[a] + 1 : block_[a] - 1;
        exit_[a] = exit_sample(a);
      }
    }
    return run;
  }

 private:
  static constexpr int64_t kNever = std::numeric_limits<int64_t>::max();
  // The first sample past the current block's face along axis a that the ray leaves by (at least
  // the current sample + 1); kNever where it leaves the volume, or the ray ends, first.
  int64_t exit_sample(int a) const {
    const double s = step_[a];
    double t;
    if (s > 0 && block_[a] + 1 < count_[a]) {
      t = ((block_[a] + 1.0) * lattice_->edge - 0.5 - origin_[a]) / s;
    } else if (s < 0 && block_[a] > 0) {
      t = (double(block_[a]) * lattice_->edge - 0.5 - origin_[a]) / s;
    } else {
      return kNever;
    }
    if (!(t < double(last_))) return kNever;
    return first_sample_past(t, n_);
  }

  const BlockLattice* lattice_ = nullptr;
  int32_t last_ = 0, n_ = 0;
  uint32_t block_[3] = {}, count_[3] = {};
  double origin_[3] = {}, step_[3] = {};
  int64_t exit_[3] = {};
};

// Whether a block walk started afresh at sample n of `ray` (BlockWalk::start) is in the state a
// walk from the ray's first sample is in when a segment begins at n. Both steps' exits agree
// once their blocks do, and the fresh walk's block is the one that owns sample n's point, which
// is the block the walk reached unless that point lies within rounding distance of one of the
// block's faces: the point is required to lie clear of them (by far more than the float sample
// point's rounding).
inline bool walk_resumes_at(const RayGeometry::Ray& ray, int32_t n, const BlockLattice& lattice) {
  constexpr float kClear = 1.0f / 64;
  const auto p = RayGeometry::sample_point(ray, n);
  const uint32_t count[3] = {lattice.blocks.x, lattice.blocks.y, lattice.blocks.z};
  for (int a = 0; a < 3; ++a) {
    const uint32_t block = static_cast<uint32_t>(std::clamp(owner(p[a]), 0, lattice.last[a])) / lattice.edge;
    const float low_face = float(block * lattice.edge) - 0.5f, high_face = float((block + 1) * lattice.edge) - 0.5f;
    if (block > 0 && !(p[a] - low_face > kClear)) return false;
    if (block + 1 < count[a] && !(high_face - p[a] > kClear)) return false;
  }
  return true;
}

}  // namespace render::internal

#endif  // RENDER_SRC_BLOCK_WALK_H_
