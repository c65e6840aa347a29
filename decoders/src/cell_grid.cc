#include "cell_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace render::internal {
namespace {

uint32_t cells_along(uint32_t voxels) { return (voxels + kCellEdge - 1) >> kCellShift; }

}  // namespace

void CellGrid::build(const v4d::Volume& volume, v4d::ThreadPool& pool) {
  dims_ = volume.dims();
  cells_ = {cells_along(dims_.x), cells_along(dims_.y), cells_along(dims_.z)};
  const uint64_t n = cells_.voxel_count();
  min_.assign(n, 0);
  max_.assign(n, 0);
  // One task per z-row of cells: each writes only its own cells.
  pool.parallel_for(uint64_t{cells_.y} * cells_.z, [&](size_t row) {
    for (uint32_t cx = 0; cx < cells_.x; ++cx) compute_cell(volume, uint64_t{row} * cells_.x + cx);
  });
}

void CellGrid::update(const v4d::Volume& volume, const std::vector<VoxelBox>& changed, v4d::ThreadPool& pool) {
  if (volume.dims() != dims_ || min_.empty()) {
    build(volume, pool);
    return;
  }
  uint64_t changed_voxels = 0;
  for (const VoxelBox& box : changed) changed_voxels += box.extent.voxel_count();
  if (changed_voxels >= volume.voxel_count() / 4) {
    build(volume, pool);
    return;
  }
  std::vector<uint8_t> mark(size(), 0);
  for (const VoxelBox& box : changed) {
    if (box.extent.x == 0 || box.extent.y == 0 || box.extent.z == 0) continue;
    // A cell's samples read voxels up to kReach beyond it: grow the box by as much.
    auto lo = [](uint32_t o) { return (o > kReach ? o - kReach : 0) >> kCellShift; };
    auto hi = [](uint32_t o, uint32_t e, uint32_t cells) {
      return std::min<uint64_t>((uint64_t{o} + e - 1 + kReach) >> kCellShift, cells - 1);
    };
    for (uint64_t z = lo(box.origin.z); z <= hi(box.origin.z, box.extent.z, cells_.z); ++z)
      for (uint64_t y = lo(box.origin.y); y <= hi(box.origin.y, box.extent.y, cells_.y); ++y)
        for (uint64_t x = lo(box.origin.x); x <= hi(box.origin.x, box.extent.x, cells_.x); ++x)
          mark[index(uint32_t(x), uint32_t(y), uint32_t(z))] = 1;
  }
  std::vector<uint64_t> cells;
  for (uint64_t i = 0; i < mark.size(); ++i) if (mark[i]) cells.push_back(i);
  compute_cells(volume, cells, pool);
}

void CellGrid::compute_cells(const v4d::Volume& volume, const std::vector<uint64_t>& cells, v4d::ThreadPool& pool) {
  constexpr size_t kPerTask = 64;
  pool.parallel_for((cells.size() + kPerTask - 1) / kPerTask, [&](size_t task) {
    const size_t end = std::min(cells.size(), (task + 1) * kPerTask);
    for (size_t i = task * kPerTask; i < end; ++i) compute_cell(volume, cells[i]);
  });
}

void CellGrid::compute_cell(const v4d::Volume& volume, uint64_t cell) {
  const uint32_t cx = static_cast<uint32_t>(cell % cells_.x);
  const uint32_t cy = static_cast<uint32_t>((cell / cells_.x) % cells_.y);
  const uint32_t cz = static_cast<uint32_t>(cell / (uint64_t{cells_.x} * cells_.y));
  auto range = [](uint32_t c, uint32_t dim, uint32_t& lo, uint32_t& hi) {
    const int64_t first = int64_t{c} * kCellEdge - kReach;
    const int64_t last = int64_t{c} * kCellEdge + kCellEdge - 1 + kReach;
    lo = static_cast<uint32_t>(std::max<int64_t>(first, 0));
    hi = static_cast<uint32_t>(std::min<int64_t>(last, int64_t{dim} - 1));
  };
  uint32_t x0, x1, y0, y1, z0, z1;
  range(cx, dims_.x, x0, x1);
  range(cy, dims_.y, y0, y1);
  range(cz, dims_.z, z0, z1);
  v4d::visit_voxel_type(volume.type(), [&](auto tag) {
    using T = decltype(tag);
    const T* v = volume.voxels<T>().data();
    float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
    bool nan = false;
    for (uint32_t z = z0; z <= z1; ++z) {
      for (uint32_t y = y0; y <= y1; ++y) {
        const T* row = v + volume.index(0, y, z);
        T rlo = row[x0], rhi = row[x0];
        for (uint32_t x = x0; x <= x1; ++x) {
          if constexpr (std::is_floating_point_v<T>) {
            if (row[x] != row[x]) nan = true;
          }
          rlo = row[x] < rlo ? row[x] : rlo;
          rhi = row[x] > rhi ? row[x] : rhi;
        }
        lo = std::min(lo, static_cast<float>(rlo));
        hi = std::max(hi, static_cast<float>(rhi));
      }
    }
    if (nan) {  // never skipped, never constant
      lo = -std::numeric_limits<float>::infinity();
      hi = std::numeric_limits<float>::infinity();
    }
    min_[cell] = lo;
    max_[cell] = hi;
  });
}

}  // namespace render::internal
