#include "gradient_volume.h"

#include "cell_grid.h"

#include <algorithm>

#include "v4d/large_allocation.h"

namespace render::internal {

v4d::Status GradientVolume::build(const v4d::Volume& volume, const std::array<float, 9>& to_world, v4d::ThreadPool& pool,
                                  uint64_t max_bytes) {
  to_world_ = to_world;
  const uint64_t voxels = volume.voxel_count();
  if (voxels > max_bytes / sizeof(Float4)) {
    return v4d::Status(v4d::ErrorCode::kLimitExceeded, "raycast: shading this volume needs " + std::to_string(voxels * sizeof(Float4) >> 20) +
                                                           " MiB of gradients, above the renderer's limit");
  }
  dims_ = volume.dims();
  if (size_ != voxels) {
    data_.reset();
    size_ = 0;
    void* memory = v4d::allocate_large(voxels * sizeof(Float4));  // left unwritten here
    if (!memory) return v4d::Status(v4d::ErrorCode::kLimitExceeded, "raycast: out of memory for the gradients");
    data_.reset(static_cast<Float4*>(memory));
    size_ = voxels;
  }
  pool.parallel_for(dims_.z, [&](size_t z) { compute_rows(volume, static_cast<uint32_t>(z), 0, dims_.y, 0, dims_.x); });
  return v4d::Status();
}

v4d::Status GradientVolume::update(const v4d::Volume& volume, const std::array<float, 9>& to_world,
                                   const std::vector<VoxelBox>& changed, v4d::ThreadPool& pool, uint64_t max_bytes) {
  if (volume.dims() != dims_ || size_ == 0 || to_world != to_world_) return build(volume, to_world, pool, max_bytes);
  if (mostly_changed(changed, volume)) return build(volume, to_world, pool, max_bytes);
  // A voxel's central difference reads its neighbours: recompute the changed boxes grown by one
  // voxel, as the disjoint 8³ pieces they touch, one task per piece.
  constexpr uint32_t kPiece = 8;
  const v4d::Dims pieces{(dims_.x + kPiece - 1) / kPiece, (dims_.y + kPiece - 1) / kPiece, (dims_.z + kPiece - 1) / kPiece};
  std::vector<uint8_t> mark(pieces.voxel_count(), 0);
  for (const VoxelBox& box : changed) mark_touched(box, 1, kPiece, pieces, mark);
  std::vector<uint64_t> todo;
  for (uint64_t i = 0; i < mark.size(); ++i) if (mark[i]) todo.push_back(i);
  pool.parallel_for(todo.size(), [&](size_t i) {
    const uint32_t px = static_cast<uint32_t>(todo[i] % pieces.x), py = static_cast<uint32_t>((todo[i] / pieces.x) % pieces.y),
                   pz = static_cast<uint32_t>(todo[i] / (uint64_t{pieces.x} * pieces.y));
    const uint32_t x0 = px * kPiece, y0 = py * kPiece, z0 = pz * kPiece;
    const uint32_t x1 = std::min(x0 + kPiece, dims_.x), y1 = std::min(y0 + kPiece, dims_.y), z1 = std::min(z0 + kPiece, dims_.z);
    for (uint32_t z = z0; z < z1; ++z) compute_rows(volume, z, y0, y1, x0, x1);
  });
  return v4d::Status();
}

void GradientVolume::compute_rows(const v4d::Volume& volume, uint32_t z, uint32_t y0, uint32_t y1, uint32_t x0, uint32_t x1) {
  const v4d::Dims d = dims_;
  v4d::visit_voxel_type(volume.type(), [&](auto tag) {
    using T = decltype(tag);
    const T* v = volume.voxels<T>().data();
    const uint64_t sy = d.x, sz = uint64_t{d.x} * d.y;
    const uint32_t zm = z > 0 ? z - 1 : 0, zp = std::min(z + 1, d.z - 1);
    for (uint32_t y = y0; y < y1; ++y) {
      const uint32_t ym = y > 0 ? y - 1 : 0, yp = std::min(y + 1, d.y - 1);
      const T* row = v + z * sz + y * sy;
      const T* row_ym = v + z * sz + ym * sy;
      const T* row_yp = v + z * sz + yp * sy;
      const T* row_zm = v + zm * sz + y * sy;
      const T* row_zp = v + zp * sz + y * sy;
      Float4* out = data_.get() + z * sz + y * sy;
      for (uint32_t x = x0; x < x1; ++x) {
        const uint32_t xm = x > 0 ? x - 1 : 0, xp = std::min(x + 1, d.x - 1);
        const float gx = 0.5f * (float(row[xp]) - float(row[xm]));
        const float gy = 0.5f * (float(row_yp[x]) - float(row_ym[x]));
        const float gz = 0.5f * (float(row_zp[x]) - float(row_zm[x]));
        const auto& m = to_world_;
        out[x] = Float4{float(row[x]), m[0] * gx + m[1] * gy + m[2] * gz, m[3] * gx + m[4] * gy + m[5] * gz,
                        m[6] * gx + m[7] * gy + m[8] * gz};
      }
    }
  });
}

}  // namespace render::internal
