// The volume as the shading kernel reads it: per voxel its value and its central-difference
// gradient (indices clamped to the volume), turned into world space by J⁻ᵀ, four floats side by
// side. A sample then
// interpolates value and gradient together from its cell's 8 corners — 8 loads and 7 vector lerps
// instead of 32 scalar loads and 49 lerps (spec/rendering.md §3 defines the gradient this way).
#ifndef RENDER_SRC_GRADIENT_VOLUME_H_
#define RENDER_SRC_GRADIENT_VOLUME_H_

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "float4.h"
#include "render/brick_frame.h"
#include "v4d/large_allocation.h"
#include "v4d/status.h"
#include "v4d/thread_pool.h"
#include "v4d/volume.h"

namespace render::internal {


class GradientVolume {
 public:
  // Computes every voxel; kLimitExceeded above max_bytes (16 bytes per voxel).
  // to_world: J⁻ᵀ, row-major.
  v4d::Status build(const v4d::Volume& volume, const std::array<float, 9>& to_world, v4d::ThreadPool& pool, uint64_t max_bytes);
  // Recomputes the voxels whose value or neighbours lie in `changed`.
  v4d::Status update(const v4d::Volume& volume, const std::array<float, 9>& to_world, const std::vector<VoxelBox>& changed,
                     v4d::ThreadPool& pool, uint64_t max_bytes);
  const Float4* data() const { return data_.get(); }
  bool empty() const { return size_ == 0; }

 private:
  void compute_rows(const v4d::Volume& volume, uint32_t z, uint32_t y0, uint32_t y1, uint32_t x0, uint32_t x1);
  v4d::Dims dims_{0, 0, 0};
  std::array<float, 9> to_world_{};
  // Not a std::vector: every voxel is written by build(), so no zeroing pass first; the
  // allocation is kept while the volume size stays. On huge pages (v4d/large_allocation.h): a
  // fresh allocation is first touched by build(), and faulting in 128 MiB as 4 KiB pages cost
  // more than computing the gradients (the regular ray-caster's 4D cycle, which builds a new
  // volume per step, went from 480–530 to 260–300 ms per step at 256×256×128; warm frames are
  // unchanged).
  struct Free {
    void operator()(Float4* p) const { v4d::free_large(p); }
  };
  std::unique_ptr<Float4[], Free> data_;
  uint64_t size_ = 0;
};

}  // namespace render::internal

#endif  // RENDER_SRC_GRADIENT_VOLUME_H_
