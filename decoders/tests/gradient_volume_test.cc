#include "gradient_volume.h"

#include <algorithm>
#include <cstring>

#include <gtest/gtest.h>

#include "cell_groups.h"
#include "test_util.h"

namespace render::internal {
namespace {

constexpr std::array<float, 9> kToWorld{1, 0, 0, 0, 0.5f, 0, 0, 0, 2};

v4d::Volume phantom_step(uint32_t t) {
  // Not multiples of 8: partial pieces at the far faces.
  auto seq = v4d::testing::make_test_phantom(v4d::PhantomKind::kVessels, {37, 30, 21}, 4);
  v4d::Volume volume;
  EXPECT_TRUE(seq->read_step(t, volume).ok());
  return volume;
}

bool same(const Float4& a, const Float4& b) { return std::memcmp(&a, &b, sizeof(Float4)) == 0; }

// Every voxel that a sample owned by a sampled cell can read (its cell grown by two voxels: the
// far corner and a rounding margin) matches a volume computed whole, bit for bit.
void expect_sampled_neighbourhoods_match(const GradientVolume& lazy, const GradientVolume& whole, const v4d::Dims dims,
                                         const std::vector<uint8_t>& cls, v4d::Dims cells) {
  for (uint32_t cz = 0; cz < cells.z; ++cz)
    for (uint32_t cy = 0; cy < cells.y; ++cy)
      for (uint32_t cx = 0; cx < cells.x; ++cx) {
        if (cls[(uint64_t{cz} * cells.y + cy) * cells.x + cx] != kSampleCell) continue;
        const uint32_t c[3] = {cx, cy, cz}, d[3] = {dims.x, dims.y, dims.z};
        uint32_t lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = c[a] * 8 >= 2 ? c[a] * 8 - 2 : 0;
          hi[a] = std::min(c[a] * 8 + 9, d[a] - 1);
        }
        for (uint32_t z = lo[2]; z <= hi[2]; ++z)
          for (uint32_t y = lo[1]; y <= hi[1]; ++y)
            for (uint32_t x = lo[0]; x <= hi[0]; ++x) {
              const uint64_t i = (uint64_t{z} * dims.y + y) * dims.x + x;
              ASSERT_TRUE(same(lazy.data()[i], whole.data()[i])) << "voxel " << x << "," << y << "," << z;
            }
      }
}

// Voxel (x, y, z) as spec/rendering.md §3 defines it: its value and J⁻ᵀ times its central
// differences, indices clamped to the volume, in the operation order the renderer uses.
template <class T>
Float4 expected_voxel(const v4d::Volume& v, const std::array<float, 9>& m, uint32_t x, uint32_t y, uint32_t z) {
  const v4d::Dims d = v.dims();
  const auto at = [&](int64_t i, int64_t j, int64_t k) {
    i = std::clamp<int64_t>(i, 0, d.x - 1), j = std::clamp<int64_t>(j, 0, d.y - 1), k = std::clamp<int64_t>(k, 0, d.z - 1);
    return float(v.voxels<T>()[(uint64_t(k) * d.y + uint64_t(j)) * d.x + uint64_t(i)]);
  };
  const float gx = 0.5f * (at(x + 1, y, z) - at(int64_t{x} - 1, y, z));
  const float gy = 0.5f * (at(x, y + 1, z) - at(x, int64_t{y} - 1, z));
  const float gz = 0.5f * (at(x, y, z + 1) - at(x, y, int64_t{z} - 1));
  return Float4{at(x, y, z), m[0] * gx + m[1] * gy + m[2] * gz, m[3] * gx + m[4] * gy + m[5] * gz, m[6] * gx + m[7] * gy + m[8] * gz};
}

template <class T>
void expect_every_voxel_matches_the_definition(const v4d::Volume& volume) {
  // Not diagonal, so that each world component mixes all three differences.
  const std::array<float, 9> to_world{0.9f, -0.3f, 0.2f, 0.1f, 0.7f, -0.4f, 0.3f, 0.2f, 1.1f};
  v4d::ThreadPool pool(2);
  GradientVolume whole;
  ASSERT_TRUE(whole.build(volume, to_world, pool, uint64_t{1} << 30).ok());
  const v4d::Dims d = volume.dims();
  for (uint32_t z = 0; z < d.z; ++z)
    for (uint32_t y = 0; y < d.y; ++y)
      for (uint32_t x = 0; x < d.x; ++x) {
        const Float4 want = expected_voxel<T>(volume, to_world, x, y, z);
        ASSERT_TRUE(same(whole.data()[(uint64_t{z} * d.y + y) * d.x + x], want)) << "voxel " << x << "," << y << "," << z;
      }
}

// The rows go four voxels at a time where both x neighbours lie inside, voxel by voxel at their
// ends: widths around a multiple of four, one and two voxels wide, and every voxel type.
TEST(GradientVolume, EveryVoxelIsItsValueAndWorldCentralDifferences) {
  expect_every_voxel_matches_the_definition<uint16_t>(phantom_step(1));
  uint32_t seed = 12345;
  const auto next = [&] { return seed = seed * 1103515245u + 12345u, seed >> 8; };
  for (const v4d::Dims dims : {v4d::Dims{1, 3, 2}, v4d::Dims{2, 2, 2}, v4d::Dims{5, 3, 2}, v4d::Dims{8, 2, 3}, v4d::Dims{13, 4, 3}}) {
    v4d::Volume u8(dims, v4d::VoxelType::kU8), s16(dims, v4d::VoxelType::kI16), f32(dims, v4d::VoxelType::kF32);
    for (auto& v : u8.voxels<uint8_t>()) v = static_cast<uint8_t>(next());
    for (auto& v : s16.voxels<int16_t>()) v = static_cast<int16_t>(next());
    for (auto& v : f32.voxels<float>()) v = static_cast<float>(next() % 100000) * 0.37f - 9000.0f;
    expect_every_voxel_matches_the_definition<uint8_t>(u8);
    expect_every_voxel_matches_the_definition<int16_t>(s16);
    expect_every_voxel_matches_the_definition<float>(f32);
  }
}

TEST(GradientVolume, ComputesWhatSampledCellsReadAndNothingFarFromThem) {
  const v4d::Volume volume = phantom_step(0);
  const v4d::Dims cells{5, 4, 3};
  v4d::ThreadPool pool(2);
  GradientVolume whole, lazy;
  ASSERT_TRUE(whole.build(volume, kToWorld, pool, uint64_t{1} << 30).ok());
  ASSERT_TRUE(lazy.reset(volume, kToWorld, uint64_t{1} << 30).ok());
  EXPECT_EQ(lazy.computed_pieces(), 0u);
  std::vector<uint8_t> cls(cells.voxel_count(), kTransparentCell);
  cls[0] = kSampleCell;                          // a corner
  cls[(2 * cells.y + 3) * cells.x + 4] = kSampleCell;  // the far corner (partial pieces)
  cls[(1 * cells.y + 2) * cells.x + 2] = kConstantCell;  // closed form: reads no gradient
  lazy.ensure(volume, cls, pool);
  // Each sampled corner cell and its neighbours: 2×2×2 pieces each.
  EXPECT_EQ(lazy.computed_pieces(), 16u);
  expect_sampled_neighbourhoods_match(lazy, whole, volume.dims(), cls, cells);

  // More cells sampled (a new TF): the new ones are computed, the old ones kept. The cell's
  // 3×3×3 pieces share 2 with the first corner's and 4 with the far corner's.
  cls[(1 * cells.y + 2) * cells.x + 2] = kSampleCell;
  lazy.ensure(volume, cls, pool);
  EXPECT_EQ(lazy.computed_pieces(), 16u + 27u - 6u);
  expect_sampled_neighbourhoods_match(lazy, whole, volume.dims(), cls, cells);
}

TEST(GradientVolume, ChangedVoxelsMakeTheirPiecesStaleOnceEverythingChanged) {
  const v4d::Volume before = phantom_step(0), after = phantom_step(3);
  const v4d::Dims cells{5, 4, 3};
  v4d::ThreadPool pool(2);
  std::vector<uint8_t> cls(cells.voxel_count(), kSampleCell);
  GradientVolume lazy, whole;
  ASSERT_TRUE(lazy.reset(before, kToWorld, uint64_t{1} << 30).ok());
  lazy.ensure(before, cls, pool);
  EXPECT_EQ(lazy.computed_pieces(), cells.voxel_count());
  // Everything changed, announced as one box: every piece is computed again from `after`.
  ASSERT_TRUE(lazy.invalidate(after, kToWorld, {VoxelBox{{0, 0, 0}, after.dims()}}, uint64_t{1} << 30).ok());
  lazy.ensure(after, cls, pool);
  ASSERT_TRUE(whole.build(after, kToWorld, pool, uint64_t{1} << 30).ok());
  expect_sampled_neighbourhoods_match(lazy, whole, after.dims(), cls, cells);
}

// Changes patch the computed pieces over the changed voxels grown by one (bit for bit what a
// build of the new voxels holds), and only where this frame samples; a patch no sample reads
// leaves its piece stale, to be computed whole when one does.
TEST(GradientVolume, ChangedVoxelsArePatchedWhereSampledAndGoStaleElsewhere) {
  const v4d::Volume before = phantom_step(0);
  ASSERT_EQ(before.type(), v4d::VoxelType::kU16);
  const v4d::Dims cells{5, 4, 3};
  v4d::ThreadPool pool(2);
  const std::vector<uint8_t> all(cells.voxel_count(), kSampleCell);
  GradientVolume lazy, whole;
  ASSERT_TRUE(lazy.reset(before, kToWorld, uint64_t{1} << 30).ok());
  lazy.ensure(before, all, pool);

  // One voxel inside a piece, and a box across piece faces near the far corner (dims 37×30×21).
  v4d::Volume after = before;
  auto set = [&](v4d::Volume& v, const VoxelBox& box, uint16_t value) {
    auto voxels = v.voxels<uint16_t>();
    for (uint32_t z = box.origin.z; z < box.origin.z + box.extent.z; ++z)
      for (uint32_t y = box.origin.y; y < box.origin.y + box.extent.y; ++y)
        for (uint32_t x = box.origin.x; x < box.origin.x + box.extent.x; ++x)
          voxels[(uint64_t{z} * v.dims().y + y) * v.dims().x + x] = value;
  };
  const VoxelBox one{{8, 15, 16}, {1, 1, 1}}, far{{30, 22, 14}, {5, 3, 4}};
  set(after, one, 4000);
  set(after, far, 9000);
  ASSERT_TRUE(lazy.invalidate(after, kToWorld, {one, far}, uint64_t{1} << 30).ok());
  EXPECT_EQ(lazy.computed_pieces(), cells.voxel_count()) << "patched, not stale";
  lazy.ensure(after, all, pool);
  ASSERT_TRUE(whole.build(after, kToWorld, pool, uint64_t{1} << 30).ok());
  for (uint64_t i = 0; i < after.voxel_count(); ++i) ASSERT_TRUE(same(lazy.data()[i], whole.data()[i])) << "voxel " << i;

  // Only the first corner cell sampled now: the far box's pieces (voxels 29..35, 21..25, 13..18:
  // pieces 3–4, 2–3, 1–2) are far from it and go stale; what the cell reads is patched.
  v4d::Volume again = after;
  set(again, far, 100);
  const VoxelBox corner{{2, 3, 4}, {2, 2, 2}};
  set(again, corner, 7000);
  std::vector<uint8_t> cls(cells.voxel_count(), kTransparentCell);
  cls[0] = kSampleCell;
  ASSERT_TRUE(lazy.invalidate(again, kToWorld, {far, corner}, uint64_t{1} << 30).ok());
  lazy.ensure(again, cls, pool);
  EXPECT_EQ(lazy.computed_pieces(), cells.voxel_count() - 8);
  ASSERT_TRUE(whole.build(again, kToWorld, pool, uint64_t{1} << 30).ok());
  expect_sampled_neighbourhoods_match(lazy, whole, again.dims(), cls, cells);
  // Sampled again later, the stale pieces are computed whole from the voxels then.
  lazy.ensure(again, all, pool);
  EXPECT_EQ(lazy.computed_pieces(), cells.voxel_count());
  for (uint64_t i = 0; i < again.voxel_count(); ++i) ASSERT_TRUE(same(lazy.data()[i], whole.data()[i])) << "voxel " << i;
}

}  // namespace
}  // namespace render::internal
