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
  state_.assign(pieces_.voxel_count(), kStale);
  patch_.resize(pieces_.voxel_count());
  patched_.clear();
  return v4d::Status();
}

v4d::Status GradientVolume::invalidate(const v4d::Volume& volume, const std::array<float, 9>& to_world,
                                       const std::vector<VoxelBox>& changed, uint64_t max_bytes) {
  if (volume.dims() != dims_ || size_ == 0 || to_world != to_world_) return reset(volume, to_world, max_bytes);
  // Changes that, grown by a voxel, hold half the volume or more (noise that changes every
  // piece) make every piece stale, to be computed whole where sampled: their thousands of boxes
  // would make patches over whole pieces (which apply_patches makes stale too), and merging
  // them took 1.3 ms a frame of the noisy abdomen.
  uint64_t grown = 0;
  for (const VoxelBox& box : changed) grown += (uint64_t{box.extent.x} + 2) * (uint64_t{box.extent.y} + 2) * (uint64_t{box.extent.z} + 2);
  if (2 * grown >= volume.voxel_count()) {
    std::fill(state_.begin(), state_.end(), kStale);
    patched_.clear();
    return v4d::Status();
  }
  const uint32_t d[3] = {dims_.x, dims_.y, dims_.z};
  for (const VoxelBox& box : changed) {
    const uint32_t o[3] = {box.origin.x, box.origin.y, box.origin.z}, e[3] = {box.extent.x, box.extent.y, box.extent.z};
    if (e[0] == 0 || e[1] == 0 || e[2] == 0) continue;
    // The box grown by one voxel, within the volume: [lo, hi) per axis, and its pieces p0..p1.
    uint32_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(o[a] > 0 ? o[a] - 1 : 0, d[a]);
      hi[a] = static_cast<uint32_t>(std::min<uint64_t>(uint64_t{o[a]} + e[a] + 1, d[a]));
    }
    if (hi[0] <= lo[0] || hi[1] <= lo[1] || hi[2] <= lo[2]) continue;
    uint32_t p0[3], p1[3];
    for (int a = 0; a < 3; ++a) p0[a] = lo[a] / kPieceEdge, p1[a] = (hi[a] - 1) / kPieceEdge;
    for (uint32_t pz = p0[2]; pz <= p1[2]; ++pz)
      for (uint32_t py = p0[1]; py <= p1[1]; ++py)
        for (uint32_t px = p0[0]; px <= p1[0]; ++px) {
          const uint64_t i = (uint64_t{pz} * pieces_.y + py) * pieces_.x + px;
          if (state_[i] == kStale) continue;  // computed whole when a sample can read it
          const uint32_t p[3] = {px, py, pz};
          uint32_t in_lo[3], in_hi[3];
          for (int a = 0; a < 3; ++a) {
            in_lo[a] = std::max(lo[a], p[a] * kPieceEdge);
            in_hi[a] = std::min(hi[a], p[a] * kPieceEdge + kPieceEdge);  // hi is within the volume
          }
          Patch& patch = patch_[i];
          if (state_[i] == kComputed) {
            state_[i] = kPatched;
            patched_.push_back(i);
            patch = {{in_lo[0], in_lo[1], in_lo[2]}, {in_hi[0], in_hi[1], in_hi[2]}};
          } else {  // the bounding box of both
            patch.lo = {std::min(patch.lo.x, in_lo[0]), std::min(patch.lo.y, in_lo[1]), std::min(patch.lo.z, in_lo[2])};
            patch.hi = {std::max(patch.hi.x, in_hi[0]), std::max(patch.hi.y, in_hi[1]), std::max(patch.hi.z, in_hi[2])};
          }
        }
  }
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
  if (cell_class.size() != state_.size()) return ensure_all(volume, pool);  // not on this lattice
  const v4d::Dims g = pieces_;
  std::vector<uint8_t>& wanted = wanted_;
  std::vector<uint8_t>& along = along_;
  wanted.resize(cell_class.size());
  along.resize(cell_class.size());
  for (size_t i = 0; i < cell_class.size(); ++i) wanted[i] = cell_class[i] == kSampleCell;
  // Index i = (outer · extent + at) · stride + inner, for the axis of `stride` and `extent`.
  const uint64_t stride[3] = {1, g.x, uint64_t{g.x} * g.y};
  const uint32_t extent[3] = {g.x, g.y, g.z};
  for (int a = 0; a < 3; ++a) {
    const uint64_t s = stride[a], n = extent[a], outer = wanted.size() / (s * n);
    for (uint64_t o = 0; o < outer; ++o)
      for (uint64_t at = 0; at < n; ++at) {
        const uint64_t line = (o * n + at) * s;
        const uint8_t* w = wanted.data() + line;
        uint8_t* out = along.data() + line;
        for (uint64_t k = 0; k < s; ++k) out[k] = w[k] | (at > 0 ? (w - s)[k] : 0) | (at + 1 < n ? (w + s)[k] : 0);
      }
    std::swap(wanted, along);
  }
  apply_patches(volume, wanted, pool);
  compute(volume, wanted, pool);
}

void GradientVolume::ensure_all(const v4d::Volume& volume, v4d::ThreadPool& pool) {
  const std::vector<uint8_t> all(state_.size(), 1);
  apply_patches(volume, all, pool);
  compute(volume, all, pool);
}

uint64_t GradientVolume::computed_pieces() const {
  return static_cast<uint64_t>(state_.size() - std::count(state_.begin(), state_.end(), kStale));
}

// A patch that no sample of this frame can read is dropped and its piece goes stale: computing
// it now could be wasted, and a stale piece is computed whole if a later frame samples it.
void GradientVolume::apply_patches(const v4d::Volume& volume, const std::vector<uint8_t>& wanted, v4d::ThreadPool& pool) {
  std::vector<uint64_t> now;
  now.reserve(patched_.size());
  for (uint64_t i : patched_) {
    // A patch over half its piece or more makes the piece stale, to be computed whole with its
    // stale neighbours in rows the width of the run (compute()): where noise changes every
    // piece, patched piece by piece in rows of 8 to 10 voxels, the noisy abdomen's gradients took
    // 16-18 ms a frame against 7-11 computed whole.
    const Patch& patch = patch_[i];
    const uint64_t patched = uint64_t{patch.hi.x - patch.lo.x} * (patch.hi.y - patch.lo.y) * (patch.hi.z - patch.lo.z);
    if (wanted[i] && 2 * patched < uint64_t{kPieceEdge} * kPieceEdge * kPieceEdge) {
      now.push_back(i);
    } else {
      state_[i] = kStale;
    }
  }
  patched_.clear();
  pool.parallel_for(now.size(), [&](size_t k) {
    const uint64_t i = now[k];
    const Patch& patch = patch_[i];
    for (uint32_t z = patch.lo.z; z < patch.hi.z; ++z) compute_rows(volume, z, patch.lo.y, patch.hi.y, patch.lo.x, patch.hi.x);
    state_[i] = kComputed;
  });
}

// One task per row of pieces (fixed y and z), computing its runs of wanted, stale pieces a voxel
// row at a time: rows of contiguous memory, as a whole build would write them.
void GradientVolume::compute(const v4d::Volume& volume, const std::vector<uint8_t>& wanted, v4d::ThreadPool& pool) {
  const v4d::Dims g = pieces_;
  std::vector<uint32_t> rows;
  for (uint32_t r = 0; r < g.y * g.z; ++r) {
    for (uint32_t x = 0; x < g.x; ++x) {
      const uint64_t i = uint64_t{r} * g.x + x;
      if (wanted[i] && state_[i] == kStale) {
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
      if (!(wanted[row + x] && state_[row + x] == kStale)) {
        ++x;
        continue;
      }
      uint32_t end = x;
      while (end < g.x && wanted[row + end] && state_[row + end] == kStale) state_[row + end++] = kComputed;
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
    const auto& m = to_world_;
    // Voxel x of a row: its value and world gradient from the central differences.
    const auto one = [&](const T* row, const T* row_ym, const T* row_yp, const T* row_zm, const T* row_zp, uint32_t x) {
      const uint32_t xm = x > 0 ? x - 1 : 0, xp = std::min(x + 1, d.x - 1);
      const float gx = 0.5f * (float(row[xp]) - float(row[xm]));
      const float gy = 0.5f * (float(row_yp[x]) - float(row_ym[x]));
      const float gz = 0.5f * (float(row_zp[x]) - float(row_zm[x]));
      return Float4{float(row[x]), m[0] * gx + m[1] * gy + m[2] * gz, m[3] * gx + m[4] * gy + m[5] * gz,
                    m[6] * gx + m[7] * gy + m[8] * gz};
    };
    // Four voxels' values at p[0..3] as floats.
    const auto four = [](const T* p) { return Float4{float(p[0]), float(p[1]), float(p[2]), float(p[3])}; };
    Float4 mw[9];
    for (int i = 0; i < 9; ++i) mw[i] = Float4{} + m[i];
    const Float4 half = Float4{} + 0.5f;
    // The voxels whose x neighbours both lie inside the row go four at a time, with the same
    // operations in the same order per lane as one(): a later 4D frame patches the gradients
    // of some 600 pieces, and voxel by voxel that took 8 % of a later vessels frame.
    const uint32_t inner_lo = std::max(x0, 1u), inner_hi = std::min(x1, d.x - 1);
    for (uint32_t y = y0; y < y1; ++y) {
      const uint32_t ym = y > 0 ? y - 1 : 0, yp = std::min(y + 1, d.y - 1);
      const T* row = v + z * sz + y * sy;
      const T* row_ym = v + z * sz + ym * sy;
      const T* row_yp = v + z * sz + yp * sy;
      const T* row_zm = v + zm * sz + y * sy;
      const T* row_zp = v + zp * sz + y * sy;
      Float4* out = data_.get() + z * sz + y * sy;
      uint32_t x = x0;
      for (; x < x1 && x < inner_lo; ++x) out[x] = one(row, row_ym, row_yp, row_zm, row_zp, x);
      for (; x + 4 <= inner_hi; x += 4) {
        const Float4 gx = half * (four(row + x + 1) - four(row + x - 1));
        const Float4 gy = half * (four(row_yp + x) - four(row_ym + x));
        const Float4 gz = half * (four(row_zp + x) - four(row_zm + x));
        Float4 value = four(row + x);
        Float4 wx = mw[0] * gx + mw[1] * gy + mw[2] * gz;
        Float4 wy = mw[3] * gx + mw[4] * gy + mw[5] * gz;
        Float4 wz = mw[6] * gx + mw[7] * gy + mw[8] * gz;
        _MM_TRANSPOSE4_PS(value, wx, wy, wz);
        out[x] = value, out[x + 1] = wx, out[x + 2] = wy, out[x + 3] = wz;
      }
      for (; x < x1; ++x) out[x] = one(row, row_ym, row_yp, row_zm, row_zp, x);
    }
  });
}

}  // namespace render::internal
