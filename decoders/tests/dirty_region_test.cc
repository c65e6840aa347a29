#include "dirty_region.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "cell_grid.h"

namespace render::internal {
namespace {

// A segment to test: samples n0..n1 of the ray origin + n·step, in `block`, and whether it is dirty.
struct SegmentCase {
  const char* what;
  uint64_t block;
  std::array<float, 3> origin, step;
  int32_t n0, n1;
  bool dirty;
};

void expect_segments(const DirtyRegion& dirty, std::initializer_list<SegmentCase> cases) {
  for (const SegmentCase& c : cases) {
    RayGeometry::Ray r{};
    r.origin = c.origin;
    r.step = c.step;
    r.first = 0;
    r.last = 1000;
    EXPECT_EQ(dirty.segment_dirty(c.block, r, c.n0, c.n1), c.dirty) << c.what;
  }
}

// A changed voxel is read by the samples owned by voxels within 2 of it: a segment whose line
// passes within 2½ voxels of it is dirty, one that passes farther is not, and blocks its
// region cannot reach hold nothing.
TEST(DirtyRegion, ASegmentIsDirtyWhereItsSamplesCanReadAChangedVoxel) {
  const v4d::Dims dims{32, 32, 32};
  DirtyRegion dirty;
  dirty.build({VoxelBox{{10, 10, 10}, {1, 1, 1}}}, {}, dims, 16);
  dirty.place_segments();
  EXPECT_FALSE(dirty.all());
  EXPECT_EQ(dirty.dirty_blocks(), 1u);  // x, y, z 7.5 .. 12.5 lie in block 0 only
  EXPECT_TRUE(dirty.block_dirty(0));
  EXPECT_FALSE(dirty.block_dirty(1));
  expect_segments(dirty, {
      {"along x, 2.4 voxels beside it", 0, {0, 10, 12.4f}, {1, 0, 0}, 0, 15, true},
      {"along x, 2.6 voxels beside it", 0, {0, 10, 12.6f}, {1, 0, 0}, 0, 15, false},
      {"stopping at x = 7, half a voxel short", 0, {0, 10, 10}, {1, 0, 0}, 0, 7, false},
      {"stopping at x = 8", 0, {0, 10, 10}, {1, 0, 0}, 0, 8, true},
      {"diagonal through it", 0, {0, 0, 0}, {0.5f, 0.5f, 0.5f}, 0, 31, true},
      {"diagonal beside it", 0, {0, 6, 0}, {0.5f, 0.5f, 0.5f}, 0, 31, false},
      {"in block 1, which has no region", 1, {0, 10, 10}, {1, 0, 0}, 16, 31, false},
  });
}

// A region that reaches into a block by a sliver (here 1/64 of a voxel past its face) goes to
// that block too, however little of it the block holds: a sample within rounding of the face may
// be counted in either block, and one owned by voxel 15 reads voxel 13.
TEST(DirtyRegion, ARegionReachingABlockByASliverCountsThere) {
  const v4d::Dims dims{32, 32, 32};
  DirtyRegion dirty;
  dirty.build({VoxelBox{{13, 10, 10}, {1, 1, 1}}}, {}, dims, 16);  // x 10.5 .. 15.5, grown
  dirty.place_segments();
  EXPECT_TRUE(dirty.block_dirty(0));
  EXPECT_TRUE(dirty.block_dirty(1));
  expect_segments(dirty, {
      {"block 1, along x from just before its face", 1, {15.49f, 10, 10}, {1, 0, 0}, 0, 10, true},
      {"block 1, along y through the sliver", 1, {15.51f, 0, 10}, {0, 1, 0}, 0, 15, true},
      {"block 1, along y past the sliver", 1, {15.6f, 0, 10}, {0, 1, 0}, 0, 15, false},
      {"block 1, along x from past the sliver", 1, {15.6f, 10, 10}, {1, 0, 0}, 0, 10, false},
  });
}

// A cell whose class or closed-form value changed is dirty as a whole (grown by half a voxel),
// wherever the changed voxels are; it goes to the blocks whose samples it can hold.
TEST(DirtyRegion, ACellWhoseClassChangedIsDirtyWhole) {
  const v4d::Dims dims{32, 32, 32};
  const v4d::Dims cells{4, 4, 4};
  std::vector<uint8_t> changed_cells(cells.voxel_count(), 0);
  changed_cells[(uint64_t{1} * cells.y + 1) * cells.x + 3] = 1;  // cell (3, 1, 1): points x 23.5 .. 31.5
  DirtyRegion dirty;
  dirty.build({}, changed_cells, dims, 16);
  dirty.place_segments();
  // Blocks of 2×2×2: the cell lies in block (1, 0, 0) and touches the faces it shares with
  // (1, 1, 0), (1, 0, 1) and (1, 1, 1) (y, z 7 .. 16 grown), whose samples by rounding it can hold.
  EXPECT_FALSE(dirty.block_dirty(0));
  EXPECT_TRUE(dirty.block_dirty(1));
  EXPECT_EQ(dirty.dirty_blocks(), 4u);
  expect_segments(dirty, {
      {"along x through the cell", 1, {0, 12, 12}, {1, 0, 0}, 16, 31, true},
      {"along x, stopping at x = 22", 1, {0, 12, 12}, {1, 0, 0}, 16, 22, false},
      {"along x, above the cell", 1, {0, 20, 12}, {1, 0, 0}, 16, 31, false},
      {"along z, within half a voxel of its far face", 1, {31, 15.9f, 0}, {0, 0, 1}, 0, 31, true},
      {"along z, past that", 1, {31, 16.1f, 0}, {0, 0, 1}, 0, 31, false},
  });
}

// A block holding many regions tests them in groups (dirty_region.cc): each region counts,
// wherever it falls among them, and the padding of the last group meets no segment.
TEST(DirtyRegion, EveryRegionOfABlockCounts) {
  const v4d::Dims dims{32, 32, 32};
  // Seven changed voxels along the diagonal of block 0, 2 apart in z: seven regions, two groups.
  std::vector<VoxelBox> changed;
  for (uint32_t k = 0; k < 7; ++k) changed.push_back(VoxelBox{{3 + k, 3 + k, 1 + 2 * k}, {1, 1, 1}});
  DirtyRegion dirty;
  dirty.build(changed, {}, dims, 16);
  dirty.place_segments();
  for (uint32_t k = 0; k < 7; ++k) {
    const float x = 3.0f + k, y = 3.0f + k;
    // Along z beside voxel k only (2.4 from it in x; the others are ≥ 1 more away in x and y).
    RayGeometry::Ray r{};
    r.origin = {x + 2.4f, y - 2.4f, 0};
    r.step = {0, 0, 1};
    r.first = 0, r.last = 1000;
    EXPECT_TRUE(dirty.segment_dirty(0, r, 0, 15)) << "region " << k;
    r.origin = {x + 2.6f, y - 2.6f, 0};
    EXPECT_FALSE(dirty.segment_dirty(0, r, 0, 15)) << "beside region " << k;
    // A one-sample segment (no direction at all) inside region k, and one outside all of them.
    r.origin = {x, y, 1.0f + 2 * k};
    EXPECT_TRUE(dirty.segment_dirty(0, r, 0, 0)) << "at region " << k;
  }
  RayGeometry::Ray far{};
  far.origin = {15, 0, 0}, far.step = {0.01f, 0.5f, 0.5f}, far.first = 0, far.last = 1000;
  EXPECT_FALSE(dirty.segment_dirty(0, far, 0, 15));  // x = 15: at least 6 from every region
  EXPECT_FALSE(dirty.segment_dirty(0, far, 0, 0));
}

TEST(DirtyRegion, AllMarksEverything) {
  DirtyRegion dirty;
  dirty.set_all(8);
  EXPECT_TRUE(dirty.all());
  EXPECT_EQ(dirty.dirty_blocks(), 8u);
  expect_segments(dirty, {{"anywhere", 5, {0, 0, 0}, {1, 0, 0}, 0, 1, true}});
}

// Every pixel with a sample that reads a changed voxel (by brute force over its samples) is
// among the marked pixels, and few others, for orthographic and perspective views, and so among
// those whose rays cross a block with a region; its last_sample is at or past every such sample,
// and its first_sample (orthographic views) at or before every one.
TEST(DirtyRegion, MarkedPixelsHoldEveryRayThatReadsAChange) {
  v4d::VolumeInfo info;
  info.dims = {40, 36, 24};
  const std::vector<VoxelBox> changed = {VoxelBox{{5, 30, 3}, {2, 4, 1}}, VoxelBox{{33, 8, 17}, {3, 1, 6}}};
  for (const Projection projection : {Projection::kOrthographic, Projection::kPerspective}) {
    Camera camera;
    camera.width = 64, camera.height = 56;
    camera.azimuth = 37, camera.elevation = -23;
    camera.projection = projection;
    auto geometry = RayGeometry::make(camera, info);
    ASSERT_TRUE(geometry.ok());
    DirtyRegion dirty;
    dirty.build(changed, {}, info.dims, 8);
    dirty.place_segments();
    std::vector<uint8_t> marked(size_t{camera.width} * camera.height, 0);
    // The bounds need no filling: every marked pixel's are set (the others are not read).
    std::vector<int32_t> last_sample(marked.size(), 12345), first_sample(marked.size(), -12345);
    const uint64_t count = dirty.mark_pixels(*geometry, camera.width, marked, &last_sample, &first_sample);
    EXPECT_EQ(count, static_cast<uint64_t>(std::count(marked.begin(), marked.end(), 1)));
    std::vector<uint8_t> marked_alone(marked.size(), 0);
    EXPECT_EQ(dirty.mark_pixels(*geometry, camera.width, marked_alone), count);
    EXPECT_EQ(marked, marked_alone);
    uint32_t reading = 0, tails = 0, heads = 0;
    for (uint32_t y = 0; y < camera.height; ++y)
      for (uint32_t x = 0; x < camera.width; ++x) {
        const RayGeometry::Ray ray = geometry->ray(x, y);
        bool reads = false;
        int32_t first_read = std::numeric_limits<int32_t>::max(), last_read = std::numeric_limits<int32_t>::min();
        for (int32_t n = ray.first; n <= ray.last; ++n) {
          const auto p = RayGeometry::sample_point(ray, n);
          for (const VoxelBox& b : changed) {
            const uint32_t o[3] = {b.origin.x, b.origin.y, b.origin.z}, e[3] = {b.extent.x, b.extent.y, b.extent.z};
            bool near = true;
            for (int a = 0; a < 3; ++a) {
              const int32_t owner = static_cast<int32_t>(std::floor(p[a] + 0.5f));
              near = near && owner >= int32_t(o[a]) - int32_t(kStencilReach) && owner <= int32_t(o[a] + e[a] - 1 + kStencilReach);
            }
            reads = reads || near;
            if (near) first_read = std::min(first_read, n), last_read = n;
          }
        }
        reading += reads;
        if (reads) {
          const size_t at = size_t{y} * camera.width + x;
          EXPECT_TRUE(marked[at]) << "pixel " << x << "," << y;
          // No sample past last_sample reads a change.
          EXPECT_GE(last_sample[at], last_read) << "pixel " << x << "," << y;
          tails += last_sample[at] < ray.last;
          // Nor any before first_sample.
          if (projection == Projection::kOrthographic) {
            EXPECT_LE(first_sample[at], first_read) << "pixel " << x << "," << y;
            heads += first_sample[at] > ray.first;
          } else {
            EXPECT_EQ(first_sample[at], std::numeric_limits<int32_t>::min());
          }
        }
      }
    EXPECT_GT(reading, 0u);
    // Few more: those whose centres lie on the regions' projected outlines (grown by the
    // regions' margins), not all of their bounding rectangles (here 2.6 times as many).
    EXPECT_LE(count, reading + reading / 4);
    EXPECT_GT(tails, reading / 4);  // and rays go on past it: tails exist
    if (projection == Projection::kOrthographic) {
      EXPECT_GT(heads, reading / 4);  // and rays begin before it: heads exist
    }
    EXPECT_LT(std::count(marked.begin(), marked.end(), 1), static_cast<long>(marked.size() / 2));
    // The pixels through blocks with a region (what decides whether reuse pays) hold them all.
    std::vector<uint8_t> through_blocks(marked.size(), 0);
    const uint64_t through = dirty.mark_block_pixels(*geometry, camera.width, through_blocks);
    EXPECT_EQ(through, static_cast<uint64_t>(std::count(through_blocks.begin(), through_blocks.end(), 1)));
    for (size_t i = 0; i < marked.size(); ++i) {
      if (marked[i]) {
        EXPECT_TRUE(through_blocks[i]) << "pixel " << i;
      }
    }
    EXPECT_GT(std::count(through_blocks.begin(), through_blocks.end(), 1), std::count(marked.begin(), marked.end(), 1));
  }
}

}  // namespace
}  // namespace render::internal
