#include "block_walk.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace render::internal {
namespace {

// 64×48×32 voxels in render blocks of 16.
constexpr BlockLattice kLattice{16, {4, 3, 2}, {63, 47, 31}};

bool in_domain(const std::array<float, 3>& p) {
  return p[0] >= -0.5f && p[0] < 63.5f && p[1] >= -0.5f && p[1] < 47.5f && p[2] >= -0.5f && p[2] < 31.5f;
}

// A ray from `origin` by `step`, sampled where its points lie in the volume (from sample −1000).
RayGeometry::Ray ray_from(std::array<float, 3> origin, std::array<float, 3> step) {
  RayGeometry::Ray ray{};
  ray.origin = origin, ray.step = step;
  ray.first = -1000;
  while (!in_domain(RayGeometry::sample_point(ray, ray.first)) && ray.first < 1000) ++ray.first;
  ray.last = ray.first - 1;
  while (in_domain(RayGeometry::sample_point(ray, ray.last + 1)) && ray.last < 100000) ++ray.last;
  return ray;
}

// The segments a walk started at sample n gives, to the ray's end.
std::vector<BlockRun> walk_from(const RayGeometry::Ray& ray, int32_t n) {
  std::vector<BlockRun> runs;
  BlockWalk walk;
  walk.start(ray, n, kLattice);
  while (n <= ray.last) {
    runs.push_back(walk.next());
    n = runs.back().end;
  }
  return runs;
}

uint64_t owning_block(const RayGeometry::Ray& ray, int32_t n) {
  const auto p = RayGeometry::sample_point(ray, n);
  uint32_t b[3];
  for (int a = 0; a < 3; ++a) b[a] = static_cast<uint32_t>(std::clamp(owner(p[a]), 0, kLattice.last[a])) / kLattice.edge;
  return (uint64_t{b[2]} * kLattice.blocks.y + b[1]) * kLattice.blocks.x + b[0];
}

// Reuse starts the walk of a ray's head at a kept segment (Head in ray_caster.cc). Wherever
// walk_resumes_at allows that, the walk started there cuts the rest of the ray into the very
// segments of the whole walk, or kept partials would be matched to other samples.
TEST(BlockWalk, AWalkResumedWhereAllowedCutsTheRestOfTheRayAsTheWholeWalk) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> inside(0.0f, 1.0f), direction(-1.0f, 1.0f);
  uint32_t segments = 0, resumable = 0;
  for (int r = 0; r < 400; ++r) {
    const std::array<float, 3> origin = {63 * inside(rng), 47 * inside(rng), 31 * inside(rng)};
    std::array<float, 3> step = {direction(rng), direction(rng), direction(rng)};
    if (r % 4 == 0) step[r / 4 % 3] = 0;  // along a face, too
    const RayGeometry::Ray ray = ray_from(origin, {0.7f * step[0], 0.7f * step[1], 0.7f * step[2]});
    if (ray.last < ray.first) continue;
    const std::vector<BlockRun> whole = walk_from(ray, ray.first);
    for (size_t i = 1; i < whole.size(); ++i) {
      const int32_t start = whole[i - 1].end;
      ++segments;
      if (!walk_resumes_at(ray, start, kLattice)) continue;
      ++resumable;
      const std::vector<BlockRun> resumed = walk_from(ray, start);
      ASSERT_EQ(resumed.size(), whole.size() - i) << "ray " << r << " segment " << i;
      for (size_t j = 0; j < resumed.size(); ++j) {
        EXPECT_EQ(resumed[j].block, whole[i + j].block) << "ray " << r << " segment " << i + j;
        EXPECT_EQ(resumed[j].end, whole[i + j].end) << "ray " << r << " segment " << i + j;
      }
    }
  }
  EXPECT_GT(segments, 500u);
  EXPECT_GT(resumable, segments * 9 / 10);  // almost every segment is a place to resume at
}

// Where a segment begins within rounding distance of a face, the block that owns its first
// sample point may be the one before the face, not the one the walk entered; a walk started
// there would go wrong, so such samples are refused. Rays along x whose samples fall a few ulps
// either side of the face x = 15.5 find such segments.
TEST(BlockWalk, ASegmentBeginningAtAFaceIsNotResumedAt) {
  uint32_t near_face = 0, owned_across = 0;
  for (const float s : {0.5f, -0.5f, 0.37f, -0.37f, 0.713f, -0.713f}) {
    for (const int32_t n : {7, 21, 40}) {
      // Sample n on the face, then the origin moved by up to 200 ulps either way.
      float origin = static_cast<float>(15.5 - double(n) * s);
      for (int k = 0; k < 200; ++k) origin = std::nextafter(origin, -1e9f);
      for (int k = 0; k <= 400; ++k, origin = std::nextafter(origin, 1e9f)) {
        const RayGeometry::Ray ray = ray_from({origin, 20.25f, 9.75f}, {s, 0, 0});
        ASSERT_GE(ray.last, ray.first);
        const std::vector<BlockRun> whole = walk_from(ray, ray.first);
        for (size_t i = 1; i < whole.size(); ++i) {
          const int32_t start = whole[i - 1].end;
          const float x = RayGeometry::sample_point(ray, start)[0];
          if (std::fabs(x - 15.5f) > 1e-3f) continue;
          ++near_face;
          EXPECT_FALSE(walk_resumes_at(ray, start, kLattice)) << "step " << s << " origin " << origin;
          owned_across += owning_block(ray, start) != whole[i].block;
        }
      }
    }
  }
  EXPECT_GT(near_face, 100u);
  EXPECT_GT(owned_across, 0u);  // the case the refusal is for does occur
}

}  // namespace
}  // namespace render::internal
