#include "dirty_region.h"

#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cell_grid.h"
#include "float4.h"

namespace render::internal {
namespace {

// Samples are attributed to cells and blocks by rounding their float positions (ray_march.h), so
// a sample within rounding distance of a face may be counted on its other side: regions are
// grown, and given to blocks, by this much more, far more than any rounding.
constexpr float kMargin = 0.5f;
// How far a sample point may lie from the straight line between its segment's end points: a few
// float roundings of coordinates below 2¹⁶ (RayGeometry::make caps rays at 2·10⁶ samples).
constexpr float kLineSlack = 1.0f / 64;

// How far from a box's projected outline a pixel's centre may lie and still be marked, in pixels:
// a pixel's ray passes through its centre (RayGeometry::ray), and its float sample points stray
// from that line by far less.
constexpr double kOutlineSlack = 1.0 / 16;

// The outline of a box's projection: the convex hull of its 8 projected corners, counter-clockwise
// in (x, y) (Andrew's monotone chain). Fewer than three points when they all lie on one line.
struct Outline {
  using Point = std::array<double, 2>;
  std::array<Point, 16> points;  // the chain needs room for twice the corners
  int size = 0;

  explicit Outline(std::array<Point, 8> corners) {
    std::sort(corners.begin(), corners.end());
    const auto cross = [](const Point& o, const Point& a, const Point& b) {
      return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    };
    int k = 0;
    for (int i = 0; i < 8; ++i) {
      while (k >= 2 && cross(points[k - 2], points[k - 1], corners[i]) <= 0) --k;
      points[k++] = corners[i];
    }
    for (int i = 6, lower = k + 1; i >= 0; --i) {
      while (k >= lower && cross(points[k - 2], points[k - 1], corners[i]) <= 0) --k;
      points[k++] = corners[i];
    }
    size = k - 1;  // the chain ends where it began
  }
};

// The x extent of an outline within the band of rows lo ≤ y ≤ hi; false where the band misses
// it. The extremes of a convex region within a band lie on its outline.
bool band_extent(const Outline& outline, double lo, double hi, double& x0, double& x1) {
  x0 = std::numeric_limits<double>::infinity(), x1 = -x0;
  for (int i = 0; i < outline.size; ++i) {
    const auto& a = outline.points[i];
    const auto& b = outline.points[(i + 1) % outline.size];
    const double ylo = std::min(a[1], b[1]), yhi = std::max(a[1], b[1]);
    if (yhi < lo || ylo > hi) continue;
    // The edge clipped to the band: its x at the clipped ends.
    const auto x_at = [&](double y) { return a[1] == b[1] ? a[0] : a[0] + (b[0] - a[0]) * ((y - a[1]) / (b[1] - a[1])); };
    const double c0 = x_at(std::max(ylo, lo)), c1 = x_at(std::min(yhi, hi));
    x0 = std::min({x0, c0, c1}), x1 = std::max({x1, c0, c1});
    if (a[1] == b[1]) x0 = std::min({x0, a[0], b[0]}), x1 = std::max({x1, a[0], b[0]});
  }
  return x0 <= x1;
}

// Where the 8 corners of the index-space box [lo, hi] land on the image; nullopt when one is
// behind a perspective eye.
std::optional<std::array<Outline::Point, 8>> projected_corners(const RayGeometry& g, const double lo[3], const double hi[3]) {
  std::array<Outline::Point, 8> corners;
  for (int c = 0; c < 8; ++c) {
    const auto q = g.project({(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1], (c & 4) ? hi[2] : lo[2]});
    if (!q) return std::nullopt;
    corners[c] = *q;
  }
  return corners;
}

// The pixels around the bounding rectangle of projected corners, one pixel wider, clipped.
std::array<int64_t, 4> rectangle_around(const RayGeometry& g, const std::array<Outline::Point, 8>& corners) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& q : corners) x0 = std::min(x0, q[0]), x1 = std::max(x1, q[0]), y0 = std::min(y0, q[1]), y1 = std::max(y1, q[1]);
  const int64_t w = g.camera().width, h = g.camera().height;
  return std::array<int64_t, 4>{std::max<int64_t>(0, static_cast<int64_t>(std::floor(x0)) - 1),
                                std::max<int64_t>(0, static_cast<int64_t>(std::floor(y0)) - 1),
                                std::min<int64_t>(w - 1, static_cast<int64_t>(std::ceil(x1)) + 1),
                                std::min<int64_t>(h - 1, static_cast<int64_t>(std::ceil(y1)) + 1)};
}

}  // namespace

std::optional<std::array<int64_t, 4>> footprint(const RayGeometry& g, const double lo[3], const double hi[3]) {
  const auto corners = projected_corners(g, lo, hi);
  if (!corners) return std::nullopt;
  return rectangle_around(g, *corners);
}

void DirtyRegion::set_all(uint64_t block_count) {
  all_ = true;
  begin_.assign(block_count + 1, 0);
  groups_.clear();
  regions_.clear();
}

// Calls visit(block) for every render block whose samples (its points, within rounding) the
// region b can hold.
template <class Visit>
void DirtyRegion::for_each_block(const Box& b, Visit&& visit) const {
  const uint32_t count[3] = {blocks_.x, blocks_.y, blocks_.z};
  uint32_t from[3], to[3];
  for (int a = 0; a < 3; ++a) {
    const auto at = [&](float p) { return std::clamp<int64_t>(static_cast<int64_t>(std::floor((p + 0.5f) / float(edge_))), 0, count[a] - 1); };
    from[a] = static_cast<uint32_t>(at(b.lo[a] - kMargin)), to[a] = static_cast<uint32_t>(at(b.hi[a] + kMargin));
  }
  for (uint32_t z = from[2]; z <= to[2]; ++z)
    for (uint32_t y = from[1]; y <= to[1]; ++y)
      for (uint32_t x = from[0]; x <= to[0]; ++x) visit((uint64_t{z} * blocks_.y + y) * blocks_.x + x);
}

void DirtyRegion::build(const std::vector<VoxelBox>& changed, const std::vector<uint8_t>& cells_changed, v4d::Dims dims,
                        uint32_t edge) {
  all_ = false;
  placed_ = false;
  dims_ = dims;
  edge_ = edge;
  groups_.clear();
  regions_.clear();
  // Index space: voxel v owns the points [v − 0.5, v + 0.5) per axis (spec/rendering.md §1), and
  // a sample owned by v reads v − 2 .. v + 2 (kStencilReach; clamped to the volume, which the
  // owner is too): a changed box [o, o + e) grown by kStencilReach voxels and a half. The sample
  // points are the float expression the kernel evaluates (RayGeometry::sample_point), so which
  // voxels a sample reads does not depend on the block or cell it is counted in; the points
  // between a segment's ends stray from the line between them by rounding only (kLineSlack).
  // Boxes that continue one another along x with the same rows (a run of wholly changed pieces)
  // are one region: their exact union, and far fewer footprints where much changed.
  std::vector<VoxelBox>& runs = runs_;
  runs.clear();
  for (const VoxelBox& box : changed) {
    if (box.extent.x == 0 || box.extent.y == 0 || box.extent.z == 0) continue;
    if (!runs.empty()) {
      VoxelBox& last = runs.back();
      if (last.origin.y == box.origin.y && last.origin.z == box.origin.z && last.extent.y == box.extent.y &&
          last.extent.z == box.extent.z && last.origin.x + last.extent.x == box.origin.x) {
        last.extent.x += box.extent.x;
        continue;
      }
    }
    runs.push_back(box);
  }
  for (const VoxelBox& box : runs) {
    const uint32_t o[3] = {box.origin.x, box.origin.y, box.origin.z}, e[3] = {box.extent.x, box.extent.y, box.extent.z};
    Box b;
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = float(o[a]) - float(kStencilReach) - 0.5f - kLineSlack;
      b.hi[a] = float(o[a] + e[a] - 1) + float(kStencilReach) + 0.5f + kLineSlack;
    }
    regions_.push_back(b);
  }
  // Cell c owns the points [8c − 0.5, 8c + 7.5).
  const auto count_along = [](uint32_t voxels, uint32_t step) { return (voxels + step - 1) / step; };
  const v4d::Dims cells{count_along(dims.x, kCellEdge), count_along(dims.y, kCellEdge), count_along(dims.z, kCellEdge)};
  for (uint64_t i = 0; i < cells_changed.size() && i < cells.voxel_count(); ++i) {
    if (!cells_changed[i]) continue;
    const uint32_t c[3] = {static_cast<uint32_t>(i % cells.x), static_cast<uint32_t>((i / cells.x) % cells.y),
                           static_cast<uint32_t>(i / (uint64_t{cells.x} * cells.y))};
    Box b;
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = float(c[a] * kCellEdge) - 0.5f - kMargin;
      b.hi[a] = float((c[a] + 1) * kCellEdge) - 0.5f + kMargin;
    }
    regions_.push_back(b);
  }

  // Each region goes to every block whose samples (its points, within rounding) it can hold.
  blocks_ = {count_along(dims.x, edge), count_along(dims.y, edge), count_along(dims.z, edge)};
  const v4d::Dims& blocks = blocks_;
  begin_.assign(blocks.voxel_count() + 1, 0);
  // Per block, how many groups of kGroup boxes it gets (place_segments() fills them).
  std::vector<uint32_t>& filled = filled_;
  filled.assign(blocks.voxel_count(), 0);
  for (const Box& b : regions_) for_each_block(b, [&](uint64_t block) { ++filled[block]; });
  for (size_t i = 0; i < filled.size(); ++i) begin_[i + 1] = begin_[i] + (filled[i] + kGroup - 1) / kGroup;
}

void DirtyRegion::place_segments() {
  if (all_ || placed_) return;
  placed_ = true;
  const v4d::Dims& blocks = blocks_;
  const uint32_t edge = edge_;
  // Per block, its boxes in groups of kGroup (the last one padded with boxes no segment meets),
  // those that fill an eighth of the block or more first: crosses() stops at the first box a
  // segment meets, and a segment through the block meets a box that fills much of it more often
  // than one that clips a corner. A later vessels playback tested 1.55 → 1.32 M groups for the
  // same 0.80 M answers (a sort by the overlap, 1.19 M, cost a frame of the noisy abdomen 1.4 %:
  // thousands of boxes).
  const float much = float(edge) * float(edge) * float(edge) / 8;
  const auto fills_much = [&](const Box& b, uint64_t block) {
    const uint32_t at[3] = {static_cast<uint32_t>(block % blocks.x), static_cast<uint32_t>((block / blocks.x) % blocks.y),
                            static_cast<uint32_t>(block / (uint64_t{blocks.x} * blocks.y))};
    float volume = 1;
    for (int a = 0; a < 3; ++a) {
      const float lo = float(at[a] * edge) - 0.5f, hi = float((at[a] + 1) * edge) - 0.5f;
      volume *= std::max(0.0f, std::min(hi, b.hi[a]) - std::max(lo, b.lo[a]));
    }
    return volume >= much;
  };
  std::vector<uint32_t>& filled = filled_;
  BoxGroup never;
  for (int a = 0; a < 3; ++a)
    for (int l = 0; l < kGroup; ++l) never.lo[a][l] = never.hi[a][l] = kNowhere;
  groups_.assign(begin_.back(), never);
  std::fill(filled.begin(), filled.end(), 0);
  for (const bool first_pass : {true, false}) {
    for (const Box& b : regions_) {
      for_each_block(b, [&](uint64_t block) {
        if (fills_much(b, block) != first_pass) return;
        const uint32_t k = filled[block]++;
        BoxGroup& g = groups_[begin_[block] + k / kGroup];
        for (int a = 0; a < 3; ++a) g.lo[a][k % kGroup] = b.lo[a], g.hi[a][k % kGroup] = b.hi[a];
      });
    }
  }
}

uint64_t DirtyRegion::dirty_blocks() const {
  uint64_t n = 0;
  for (size_t b = 0; b + 1 < begin_.size(); ++b) n += block_dirty(b);
  return n;
}

// The segment p0–p1 against each box (slabs), a group of boxes at a time: samples lie on it,
// within rounding. An axis along which the segment does not move (or by less than rounding could
// matter: the boxes are grown by far more, kLineSlack) tests p0 against the slab; the others clip
// the segment's parameter range [0, 1] by the slab's. Padding boxes lie at kNowhere, past every
// segment, so they never meet one.
bool DirtyRegion::crosses(uint32_t first, uint32_t last, const std::array<float, 3>& p0, const std::array<float, 3>& p1) const {
  Float4 origin[3], inv[3];
  bool moves[3];
  for (int a = 0; a < 3; ++a) {
    const float d = p1[a] - p0[a];
    moves[a] = std::fabs(d) > 1e-20f;
    origin[a] = Float4{} + p0[a];
    inv[a] = Float4{} + (moves[a] ? 1.0f / d : 0.0f);
  }
  const Float4 zero{}, one = Float4{} + 1.0f;
  for (uint32_t i = first; i < last; ++i) {
    const BoxGroup& g = groups_[i];
    Float4 t0 = zero, t1 = one;
    Int4 inside = ~Int4{};
    for (int a = 0; a < 3; ++a) {
      const Float4 lo = *reinterpret_cast<const Float4*>(g.lo[a]), hi = *reinterpret_cast<const Float4*>(g.hi[a]);
      if (!moves[a]) {
        inside &= (origin[a] >= lo) & (origin[a] <= hi);
        continue;
      }
      const Float4 ta = (lo - origin[a]) * inv[a], tb = (hi - origin[a]) * inv[a];
      const Int4 swap = ta > tb;
      const Float4 near = select4(swap, tb, ta), far = select4(swap, ta, tb);
      t0 = select4(near > t0, near, t0);
      t1 = select4(far < t1, far, t1);
    }
    inside &= t0 <= t1;
    if (_mm_movemask_ps(reinterpret_cast<__m128>(inside))) return true;  // one test for the group's four boxes
  }
  return false;
}

// Rays are sampled only inside the volume's domain: boxes are clipped to it.
uint64_t DirtyRegion::mark_footprint(const RayGeometry& geometry, uint32_t width, const double lo[3], const double hi[3],
                                     std::vector<uint8_t>& pixels, std::vector<int32_t>* last_sample,
                                     std::vector<int32_t>* first_sample, bool outline) const {
  const double domain[3] = {dims_.x - 0.5, dims_.y - 0.5, dims_.z - 0.5};
  double clipped_lo[3], clipped_hi[3];
  for (int a = 0; a < 3; ++a) clipped_lo[a] = std::max(lo[a], -0.5), clipped_hi[a] = std::min(hi[a], domain[a]);
  const auto corners = projected_corners(geometry, clipped_lo, clipped_hi);
  const auto rect = corners ? std::optional(rectangle_around(geometry, *corners)) : std::nullopt;
  // The box's farthest point along any ray (a linear depth, or the distance from the eye: both
  // largest at a corner), and two samples more for the float sample points' rounding; its
  // nearest, where that is a corner too (a linear depth), and two samples less.
  int32_t beyond = std::numeric_limits<int32_t>::max(), before = std::numeric_limits<int32_t>::min();
  if (rect && (last_sample || first_sample)) {
    double far = -std::numeric_limits<double>::infinity(), near = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 8; ++c) {
      const double at = geometry.sample_index({(c & 1) ? clipped_hi[0] : clipped_lo[0], (c & 2) ? clipped_hi[1] : clipped_lo[1],
                                               (c & 4) ? clipped_hi[2] : clipped_lo[2]});
      far = std::max(far, at), near = std::min(near, at);
    }
    if (far < 1e9) beyond = static_cast<int32_t>(std::ceil(far)) + 2;
    if (near > -1e9 && geometry.camera().projection == Projection::kOrthographic) before = static_cast<int32_t>(std::floor(near)) - 2;
  }
  if (!rect) {
    const uint64_t marked = static_cast<uint64_t>(std::count(pixels.begin(), pixels.end(), 0));
    std::fill(pixels.begin(), pixels.end(), 1);
    if (last_sample) std::fill(last_sample->begin(), last_sample->end(), beyond);
    if (first_sample) std::fill(first_sample->begin(), first_sample->end(), before);
    return marked;
  }
  const auto [px0, py0, px1, py1] = *rect;
  // The dirty pixels (those with bounds to set) are those whose centres lie on the box's
  // projected outline, the convex hull of its corners. The rectangle holds more, each a ray that
  // would walk its blocks and sample nothing: a later 32-step vessels step cast 4 % of the image
  // again with rectangles, 3 % with outlines, and took the same samples.
  std::optional<Outline> hull;
  if (outline) {
    if (Outline o(*corners); o.size >= 3) hull = o;
  }
  uint64_t marked = 0;
  for (int64_t y = py0; y <= py1; ++y) {
    uint8_t* row = pixels.data() + y * width;
    int64_t xa = px0, xb = px1;
    if (hull) {
      double x0, x1;
      if (!band_extent(*hull, y + 0.5 - kOutlineSlack, y + 0.5 + kOutlineSlack, x0, x1)) continue;
      xa = std::max(xa, static_cast<int64_t>(std::ceil(x0 - kOutlineSlack - 0.5)));
      xb = std::min(xb, static_cast<int64_t>(std::floor(x1 + kOutlineSlack - 0.5)));
    }
    if (xa > xb) continue;
    // A pixel marked for the first time takes this box's bounds; one marked before, the wider.
    // Loops of one job each, which the compiler vectorises: where noise changes everything,
    // every pixel is marked by dozens of boxes.
    const int64_t n = xb - xa + 1;
    uint8_t* const mark = row + xa;
    for (int64_t i = 0; i < n; ++i) marked += mark[i] == 0;
    if (last_sample) {
      int32_t* const last = last_sample->data() + y * width + xa;
      for (int64_t i = 0; i < n; ++i) last[i] = mark[i] ? std::max(last[i], beyond) : beyond;
    }
    if (first_sample) {
      int32_t* const first = first_sample->data() + y * width + xa;
      for (int64_t i = 0; i < n; ++i) first[i] = mark[i] ? std::min(first[i], before) : before;
    }
    std::fill_n(mark, n, 1);
  }
  return marked;
}

uint64_t DirtyRegion::mark_pixels(const RayGeometry& geometry, uint32_t width, std::vector<uint8_t>& dirty_pixel,
                                  std::vector<int32_t>* last_sample, std::vector<int32_t>* first_sample) const {
  if (all_) {
    const uint64_t marked = static_cast<uint64_t>(std::count(dirty_pixel.begin(), dirty_pixel.end(), 0));
    std::fill(dirty_pixel.begin(), dirty_pixel.end(), 1);
    if (last_sample) std::fill(last_sample->begin(), last_sample->end(), std::numeric_limits<int32_t>::max());
    if (first_sample) std::fill(first_sample->begin(), first_sample->end(), std::numeric_limits<int32_t>::min());
    return marked;
  }
  uint64_t marked = 0;
  for (const Box& b : regions_) {
    const double lo[3] = {b.lo[0], b.lo[1], b.lo[2]}, hi[3] = {b.hi[0], b.hi[1], b.hi[2]};
    marked += mark_footprint(geometry, width, lo, hi, dirty_pixel, last_sample, first_sample, /*outline=*/true);
  }
  return marked;
}

uint64_t DirtyRegion::mark_block_pixels(const RayGeometry& geometry, uint32_t width, std::vector<uint8_t>& pixels,
                                        uint64_t enough) const {
  if (all_) {
    const uint64_t marked = static_cast<uint64_t>(std::count(pixels.begin(), pixels.end(), 0));
    std::fill(pixels.begin(), pixels.end(), 1);
    return marked;
  }
  uint64_t marked = 0;
  for (uint64_t b = 0; b + 1 < begin_.size() && marked <= enough; ++b) {
    if (!block_dirty(b)) continue;
    const uint64_t c[3] = {b % blocks_.x, (b / blocks_.x) % blocks_.y, b / (uint64_t{blocks_.x} * blocks_.y)};
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = double(c[a] * edge_) - 0.5, hi[a] = double((c[a] + 1) * edge_) - 0.5;
    marked += mark_footprint(geometry, width, lo, hi, pixels, nullptr, nullptr, /*outline=*/false);
  }
  return marked;
}

}  // namespace render::internal
