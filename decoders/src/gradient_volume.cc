#include "gradient_volume.h"

#include <algorithm>

#include "cell_groups.h"
#include "v4d/large_allocation.h"

namespace render::internal {

v4d::Status GradientVolume::reset(const v4d::Volume& volume, const std::array<float, 9>& to_world, uint64_t max_bytes) {
  to_world_ = to_world;
  const uint64_t voxels = volume.voxel_count();
  if (voxels > max_bytes / sizeof(Float4)) {
    return v4d::Status(v4d::ErrorCode::kLimitExceeded, "raycast: shading this volume needs " + std::to_string(voxels * sizeof(Float4) >> 20) +
                                                           " MiB of gradients, above the renderer's limit");
  }
  dims_ = volume.dims();
  pieces_ = {(dims_.x + kPieceEdge - 1) / kPieceEdge, (dims_.y + kPieceEdge - 1) / kPieceEdge, (dims_.z + kPieceEdge - 1) / kPieceEdge};
  if (size_ != voxels) {
    data_.reset();
    size_ = 0;
    void* memory = v4d::allocate_large(voxels * sizeof(Float4));  // left unwritten here
    if (!memory) return v4d::Status(v4d::ErrorCode::kLimitExceeded, "raycast: out of memory for the gradients");
    data_.reset(static_cast<Float4*>(memory));
    size_ = voxels;
  }
  stale_.assign(pieces_.voxel_count(), 1);
  return v4d::Status();
}

v4d::Status GradientVolume::invalidate(const v4d::Volume& volume, const std::array<float, 9>& to_world,
                                       const std::vector<VoxelBox>& changed, uint64_t max_bytes) {
  if (volume.dims() != dims_ || size_ == 0 || to_world != to_world_) return reset(volume, to_world, max_bytes);
  // A voxel's central difference reads its neighbours: the changed boxes grown by one voxel.
  for (const VoxelBox& box : changed) mark_touched(box, 1, kPieceEdge, pieces_, stale_);
  return v4d::Status();
}

v4d::Status GradientVolume::build(const v4d::Volume& volume, const std::array<float, 9>& to_world, v4d::ThreadPool& pool,
                                  uint64_t max_bytes) {
  V4D_RETURN_IF_ERROR(reset(volume, to_world, max_bytes));
  ensure_all(volume, pool);
  return v4d::Status();
}

void GradientVolume::ensure(const v4d::Volume& volume, const std::vector<uint8_t>& cell_class, v4d::ThreadPool& pool) {
  // The sampled cells dilated by one piece along each axis in turn (x, then y, then z).
  if (cell_class.size() != stale_.size()) return ensure_all(volume, pool);  // not on this lattice
  const v4d::Dims g = pieces_;
  std::vector<uint8_t> wanted(cell_class.size()), along(cell_class.size());
  for (size_t i = 0; i < cell_class.size(); ++i) wanted[i] = cell_class[i] == kSampleCell;
  const uint64_t stride[3] = {1, g.x, uint64_t{g.x} * g.y};
  const uint32_t extent[3] = {g.x, g.y, g.z};
  for (int a = 0; a < 3; ++a) {
    for (uint64_t i = 0; i < wanted.size(); ++i) {
      const uint32_t at = static_cast<uint32_t>((i / stride[a]) % extent[a]);
      along[i] = wanted[i] | (at > 0 ? wanted[i - stride[a]] : 0) | (at + 1 < extent[a] ? wanted[i + stride[a]] : 0);
    }
    std::swap(wanted, along);
  }
  compute(volume, wanted, pool);
}

void GradientVolume::ensure_all(const v4d::Volume& volume, v4d::ThreadPool& pool) {
  compute(volume, std::vector<uint8_t>(stale_.size(), 1), pool);
}

uint64_t GradientVolume::computed_pieces() const {
  return static_cast<uint64_t>(std::count(stale_.begin(), stale_.end(), 0));
}

// One task per row of pieces (fixed y and z), computing its runs of wanted, stale pieces a voxel
// row at a time: rows of contiguous memory, as a whole build would write them.
void GradientVolume::compute(const v4d::Volume& volume, const std::vector<uint8_t>& wanted, v4d::ThreadPool& pool) {
  const v4d::Dims g = pieces_;
  std::vector<uint32_t> rows;
  for (uint32_t r = 0; r < g.y * g.z; ++r) {
    for (uint32_t x = 0; x < g.x; ++x) {
      const uint64_t i = uint64_t{r} * g.x + x;
      if (wanted[i] && stale_[i]) {
        rows.push_back(r);
        break;
      }
    }
  }
  pool.parallel_for(rows.size(), [&](size_t k) {
    const uint32_t py = rows[k] % g.y, pz = rows[k] / g.y;
    const uint64_t row = uint64_t{rows[k]} * g.x;
    const uint32_t y0 = py * kPieceEdge, y1 = std::min(y0 + kPieceEdge, dims_.y);
    const uint32_t z0 = pz * kPieceEdge, z1 = std::min(z0 + kPieceEdge, dims_.z);
    for (uint32_t x = 0; x < g.x;) {
      if (!(wanted[row + x] && stale_[row + x])) {
        ++x;
        continue;
      }
      uint32_t end = x;
      while (end < g.x && wanted[row + end] && stale_[row + end]) stale_[row + end++] = 0;
      const uint32_t x0 = x * kPieceEdge, x1 = std::min(end * kPieceEdge, dims_.x);
      for (uint32_t z = z0; z < z1; ++z) compute_rows(volume, z, y0, y1, x0, x1);
      x = end;
    }
  });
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
