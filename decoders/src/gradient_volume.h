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

#include "cell_grid.h"
#include "float4.h"
#include "render/brick_frame.h"
#include "v4d/large_allocation.h"
#include "v4d/status.h"
#include "v4d/thread_pool.h"
#include "v4d/volume.h"

namespace render::internal {

// Computed lazily, in 8³ pieces on the cell grid's lattice: a frame computes the pieces its
// sampled cells can read (ensure), and a changed region only marks its pieces stale. Pieces no
// sample reads (transparent or constant regions under the frame's TF) are never computed, and a
// fresh allocation's pages under them are never touched: faulting them in cost more than
// computing them. Lanes of the packet kernel that are masked off still load corners anywhere
// along their rays; what they load (zero pages, stale gradients) is dropped.
class GradientVolume {
 public:
  static constexpr uint32_t kPieceEdge = kCellEdge;

  // Sizes the volume for `volume` (allocating when its voxel count changes) and marks every piece
  // stale; kLimitExceeded above max_bytes (16 bytes per voxel). to_world: J⁻ᵀ, row-major.
  v4d::Status reset(const v4d::Volume& volume, const std::array<float, 9>& to_world, uint64_t max_bytes);
  // After the voxels of `changed` changed (or resets, when the size or to_world differ). A voxel's
  // central difference reads its neighbours, so each box grown by one voxel is what must be
  // computed again: a computed piece it overlaps is patched over that overlap by the next
  // ensure (when a sample can read it then; otherwise it goes stale), not computed whole. An
  // 8³ box of changes is 10³ voxels to compute again, not the 27 pieces (13,824 voxels) it
  // touches. A patch over half its piece or more makes the piece stale instead (apply_patches),
  // and so do changes over half the volume, all pieces at once.
  v4d::Status invalidate(const v4d::Volume& volume, const std::array<float, 9>& to_world, const std::vector<VoxelBox>& changed,
                         uint64_t max_bytes);
  // Computes the stale pieces a sample of a kSampleCell cell can read (the cell's piece and its
  // neighbours: corners reach one voxel past the cell, and rounding one more), and applies the
  // pending patches of those pieces. cell_class: per cell of the grid on the same lattice, x
  // fastest.
  void ensure(const v4d::Volume& volume, const std::vector<uint8_t>& cell_class, v4d::ThreadPool& pool);
  // Computes every stale piece and applies every pending patch.
  void ensure_all(const v4d::Volume& volume, v4d::ThreadPool& pool);
  // reset, then ensure_all.
  v4d::Status build(const v4d::Volume& volume, const std::array<float, 9>& to_world, v4d::ThreadPool& pool, uint64_t max_bytes);

  const Float4* data() const { return data_.get(); }
  bool empty() const { return size_ == 0; }
  // Pieces computed so far (for tests and stats).
  uint64_t computed_pieces() const;

 private:
  // Per piece: its state, and where it has a pending patch (kPatched) the voxels to compute again.
  enum PieceState : uint8_t { kComputed = 0, kStale = 1, kPatched = 2 };
  struct Patch {
    v4d::Dims lo, hi;  // voxels [lo, hi) per axis, inside the piece
  };
  void apply_patches(const v4d::Volume& volume, const std::vector<uint8_t>& wanted, v4d::ThreadPool& pool);
  void compute(const v4d::Volume& volume, const std::vector<uint8_t>& wanted, v4d::ThreadPool& pool);
  void compute_rows(const v4d::Volume& volume, uint32_t z, uint32_t y0, uint32_t y1, uint32_t x0, uint32_t x1);
  v4d::Dims dims_{0, 0, 0};
  v4d::Dims pieces_{0, 0, 0};
  std::array<float, 9> to_world_{};
  std::vector<uint8_t> state_;  // PieceState per piece, x fastest
  std::vector<Patch> patch_;    // per piece, where kPatched
  std::vector<uint64_t> patched_;  // the kPatched pieces, in the order they were first patched
  std::vector<uint8_t> wanted_, along_;  // ensure's masks, kept so that a frame allocates none
  // Not a std::vector: no zeroing pass, and the allocation is kept while the volume size stays.
  // On huge pages (v4d/large_allocation.h).
  struct Free {
    void operator()(Float4* p) const { v4d::free_large(p); }
  };
  std::unique_ptr<Float4[], Free> data_;
  uint64_t size_ = 0;
};

}  // namespace render::internal

#endif  // RENDER_SRC_GRADIENT_VOLUME_H_
