#include "cell_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace render::internal {
namespace {

constexpr uint32_t kSubShift = kCellShift - 1;  // sub-cells of 4³ voxels
constexpr uint32_t kSubEdge = 1u << kSubShift;
static_assert(kReach <= kSubEdge, "a cell's reach must fit in one ring of sub-cells");

uint32_t count_along(uint32_t voxels, uint32_t shift) { return (voxels + (1u << shift) - 1) >> shift; }

}  // namespace

void mark_touched(const VoxelBox& box, uint32_t reach, uint32_t edge, v4d::Dims grid, std::vector<uint8_t>& mark) {
  if (box.extent.x == 0 || box.extent.y == 0 || box.extent.z == 0) return;
  auto lo = [&](uint32_t o) { return (o > reach ? o - reach : 0) / edge; };
  auto hi = [&](uint32_t o, uint32_t e, uint32_t n) {
    return static_cast<uint32_t>(std::min<uint64_t>((uint64_t{o} + e - 1 + reach) / edge, n - 1));
  };
  for (uint32_t z = lo(box.origin.z); z <= hi(box.origin.z, box.extent.z, grid.z); ++z)
    for (uint32_t y = lo(box.origin.y); y <= hi(box.origin.y, box.extent.y, grid.y); ++y)
      for (uint32_t x = lo(box.origin.x); x <= hi(box.origin.x, box.extent.x, grid.x); ++x)
        mark[(uint64_t{z} * grid.y + y) * grid.x + x] = 1;
}

void mark_dependent_cells(const VoxelBox& box, v4d::Dims cells, std::vector<uint8_t>& mark) {
  mark_touched(box, kSubEdge, kCellEdge, cells, mark);
}

bool mostly_changed(const std::vector<VoxelBox>& changed, const v4d::Volume& volume) {
  uint64_t voxels = 0;
  for (const VoxelBox& box : changed) voxels += box.extent.voxel_count();
  return voxels >= volume.voxel_count() / 4;
}

// The grid is built in two levels so that the volume is read once: the raw min and max of every
// 4³ sub-cell, then each cell's from the 4×4×4 sub-cells around it (its own 2×2×2 and one ring:
// voxels 8c − 4 .. 8c + 11 per axis, which holds the 8c − kReach .. 8c + 7 + kReach a cell's
// samples read). Build and update compute the same values, so a grid updated step by step equals
// one built afresh.
void CellGrid::build(const v4d::Volume& volume, v4d::ThreadPool& pool) {
  dims_ = volume.dims();
  cells_ = {count_along(dims_.x, kCellShift), count_along(dims_.y, kCellShift), count_along(dims_.z, kCellShift)};
  subs_ = {count_along(dims_.x, kSubShift), count_along(dims_.y, kSubShift), count_along(dims_.z, kSubShift)};
  sub_min_.resize(subs_.voxel_count());
  sub_max_.resize(subs_.voxel_count());
  sub_sum_.resize(subs_.voxel_count());
  sub_sum_sq_.resize(subs_.voxel_count());
  min_.resize(cells_.voxel_count());
  max_.resize(cells_.voxel_count());
  mean_.resize(cells_.voxel_count());
  variance_.resize(cells_.voxel_count());
  pool.parallel_for(uint64_t{subs_.y} * subs_.z, [&](size_t row) {
    for (uint32_t sx = 0; sx < subs_.x; ++sx) compute_sub(volume, uint64_t{row} * subs_.x + sx);
  });
  pool.parallel_for(uint64_t{cells_.y} * cells_.z, [&](size_t row) {
    for (uint32_t cx = 0; cx < cells_.x; ++cx) compute_cell(uint64_t{row} * cells_.x + cx);
  });
}

void CellGrid::update(const v4d::Volume& volume, const std::vector<VoxelBox>& changed, v4d::ThreadPool& pool) {
  if (volume.dims() != dims_ || min_.empty() || mostly_changed(changed, volume)) {
    build(volume, pool);
    return;
  }
  // A sub-cell holds raw values; a cell reads sub-cells 2c − 1 .. 2c + 2, i.e. voxels within one
  // sub-cell edge of its own.
  std::vector<uint8_t>& sub_mark = sub_mark_;
  std::vector<uint8_t>& cell_mark = cell_mark_;
  sub_mark.assign(sub_min_.size(), 0);
  cell_mark.assign(min_.size(), 0);
  for (const VoxelBox& box : changed) {
    mark_touched(box, 0, kSubEdge, subs_, sub_mark);
    mark_dependent_cells(box, cells_, cell_mark);
  }
  std::vector<uint64_t>& subs = marked_subs_;
  std::vector<uint64_t>& cells = marked_cells_;
  subs.clear(), cells.clear();
  for (uint64_t i = 0; i < sub_mark.size(); ++i) if (sub_mark[i]) subs.push_back(i);
  for (uint64_t i = 0; i < cell_mark.size(); ++i) if (cell_mark[i]) cells.push_back(i);
  constexpr size_t kPerTask = 64;
  pool.parallel_for((subs.size() + kPerTask - 1) / kPerTask, [&](size_t task) {
    for (size_t i = task * kPerTask; i < std::min(subs.size(), (task + 1) * kPerTask); ++i) compute_sub(volume, subs[i]);
  });
  pool.parallel_for((cells.size() + kPerTask - 1) / kPerTask, [&](size_t task) {
    for (size_t i = task * kPerTask; i < std::min(cells.size(), (task + 1) * kPerTask); ++i) compute_cell(cells[i]);
  });
}

void CellGrid::compute_sub(const v4d::Volume& volume, uint64_t sub) {
  const uint32_t sx = static_cast<uint32_t>(sub % subs_.x);
  const uint32_t sy = static_cast<uint32_t>((sub / subs_.x) % subs_.y);
  const uint32_t sz = static_cast<uint32_t>(sub / (uint64_t{subs_.x} * subs_.y));
  const uint32_t x0 = sx * kSubEdge, x1 = std::min(x0 + kSubEdge, dims_.x);
  const uint32_t y0 = sy * kSubEdge, y1 = std::min(y0 + kSubEdge, dims_.y);
  const uint32_t z0 = sz * kSubEdge, z1 = std::min(z0 + kSubEdge, dims_.z);
  v4d::visit_voxel_type(volume.type(), [&](auto tag) {
    using T = decltype(tag);
    const T* v = volume.voxels<T>().data();
    float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
    double sum = 0, sum_sq = 0;
    bool nan = false;
    for (uint32_t z = z0; z < z1; ++z) {
      for (uint32_t y = y0; y < y1; ++y) {
        const T* row = v + volume.index(0, y, z);
        T rlo = row[x0], rhi = row[x0];
        for (uint32_t x = x0; x < x1; ++x) {
          if constexpr (std::is_floating_point_v<T>) {
            if (row[x] != row[x]) nan = true;
          }
          rlo = row[x] < rlo ? row[x] : rlo;
          rhi = row[x] > rhi ? row[x] : rhi;
          const double d = static_cast<double>(row[x]);
          sum += d;
          sum_sq += d * d;
        }
        lo = std::min(lo, static_cast<float>(rlo));
        hi = std::max(hi, static_cast<float>(rhi));
      }
    }
    sub_sum_[sub] = sum;
    sub_sum_sq_[sub] = sum_sq;
    if (nan) {  // never skipped, never constant
      lo = -std::numeric_limits<float>::infinity();
      hi = std::numeric_limits<float>::infinity();
    }
    sub_min_[sub] = lo;
    sub_max_[sub] = hi;
  });
}

void CellGrid::compute_cell(uint64_t cell) {
  const uint32_t c[3] = {static_cast<uint32_t>(cell % cells_.x), static_cast<uint32_t>((cell / cells_.x) % cells_.y),
                         static_cast<uint32_t>(cell / (uint64_t{cells_.x} * cells_.y))};
  const uint32_t n[3] = {subs_.x, subs_.y, subs_.z};
  uint32_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = 2 * c[a] >= 1 ? 2 * c[a] - 1 : 0;
    hi[a] = std::min(2 * c[a] + 2, n[a] - 1);
  }
  float mn = std::numeric_limits<float>::infinity(), mx = -std::numeric_limits<float>::infinity();
  for (uint32_t z = lo[2]; z <= hi[2]; ++z)
    for (uint32_t y = lo[1]; y <= hi[1]; ++y)
      for (uint32_t x = lo[0]; x <= hi[0]; ++x) {
        const uint64_t s = (uint64_t{z} * subs_.y + y) * subs_.x + x;
        mn = std::min(mn, sub_min_[s]);
        mx = std::max(mx, sub_max_[s]);
      }
  min_[cell] = mn;
  max_[cell] = mx;
  // Mean and variance over the cell's own voxels: its 2×2×2 sub-cells.
  double sum = 0, sum_sq = 0;
  uint64_t count = 0;
  uint32_t own_hi[3], vox[3] = {dims_.x, dims_.y, dims_.z};
  for (int a = 0; a < 3; ++a) own_hi[a] = std::min(2 * c[a] + 1, n[a] - 1);
  for (uint32_t z = 2 * c[2]; z <= own_hi[2]; ++z)
    for (uint32_t y = 2 * c[1]; y <= own_hi[1]; ++y)
      for (uint32_t x = 2 * c[0]; x <= own_hi[0]; ++x) {
        const uint64_t s = (uint64_t{z} * subs_.y + y) * subs_.x + x;
        sum += sub_sum_[s];
        sum_sq += sub_sum_sq_[s];
      }
  for (int a = 0; a < 3; ++a) {
    const uint32_t first = c[a] * kCellEdge, last = std::min(first + kCellEdge, vox[a]);
    count = (a == 0 ? 1 : count) * (last - first);
  }
  const double m = sum / double(count);
  mean_[cell] = static_cast<float>(m);
  variance_[cell] = static_cast<float>(std::max(0.0, sum_sq / double(count) - m * m));
}

}  // namespace render::internal
