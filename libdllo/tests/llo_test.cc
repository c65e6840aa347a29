#include "dllo/llo.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "v4d/metrics.h"
#include "v4d/phantom.h"

namespace dllo {
namespace {

using v4d::Dims;
using v4d::Volume;
using v4d::VoxelType;

Volume phantom_step(v4d::PhantomKind kind, VoxelType type, Dims dims, uint32_t t = 0) {
  v4d::PhantomOptions o;
  o.kind = kind;
  o.type = type;
  o.dims = dims;
  o.steps = t + 1;
  auto seq = v4d::make_phantom(o);
  Volume v;
  EXPECT_TRUE((*seq)->read_step(t, v).ok());
  return v;
}

TEST(Llo, given_lossless_expect_bit_exact_reconstruction_for_every_type_and_forest) {
  for (VoxelType type : {VoxelType::kU8, VoxelType::kU16, VoxelType::kI16, VoxelType::kF32}) {
    const Volume v = phantom_step(v4d::PhantomKind::kVessels, type, {45, 38, 21});
    for (auto [root, leaf] : {std::pair{4, 1}, std::pair{5, 2}, std::pair{3, 3}, std::pair{6, 0}}) {
      auto f = Forest::make(v.dims(), static_cast<uint8_t>(root), static_cast<uint8_t>(leaf));
      ASSERT_TRUE(f.ok());
      auto leaves = build_llo(v, *f, {});
      ASSERT_TRUE(leaves.ok()) << leaves.status().to_string();
      Volume back;
      ASSERT_TRUE(reconstruct_llo(*f, type, *leaves, 0, back).ok());
      EXPECT_TRUE(back == v) << v4d::voxel_type_name(type) << " root " << root << " leaf " << leaf;
      for (size_t i = 1; i < leaves->size(); ++i) {
        EXPECT_LT(f->order((*leaves)[i - 1].key), f->order((*leaves)[i].key)) << "forest order";
      }
    }
  }
}

TEST(Llo, given_empty_background_expect_white_octants_dropped) {
  const Volume v = phantom_step(v4d::PhantomKind::kVessels, VoxelType::kU16, {64, 64, 32});
  auto f = Forest::make(v.dims(), 5, 1);
  auto leaves = build_llo(v, *f, {});
  ASSERT_TRUE(leaves.ok());
  uint64_t covered = 0;
  for (const Leaf& l : *leaves) covered += f->box(l.key).voxel_count();
  EXPECT_LT(covered, v.voxel_count() / 2) << "the vessels' empty background is not stored";
}

TEST(Llo, given_a_constant_region_expect_siblings_merged_up_to_a_root) {
  // 40×32×16 in roots of 16: the region x < 16 is one value, the rest a ramp.
  Volume v({40, 32, 16}, VoxelType::kU8);
  auto s = v.voxels<uint8_t>();
  for (uint32_t z = 0, i = 0; z < 16; ++z)
    for (uint32_t y = 0; y < 32; ++y)
      for (uint32_t x = 0; x < 40; ++x, ++i) s[i] = static_cast<uint8_t>(x < 16 ? 7 : x + y);
  auto f = Forest::make(v.dims(), 4, 1);
  auto leaves = build_llo(v, *f, {});
  ASSERT_TRUE(leaves.ok());
  int roots = 0;
  for (const Leaf& l : *leaves) roots += l.key.depth == 0;
  EXPECT_EQ(roots, 2) << "the two roots at x < 16 are single leaves";
  Volume back;
  ASSERT_TRUE(reconstruct_llo(*f, VoxelType::kU8, *leaves, 0, back).ok());
  EXPECT_TRUE(back == v);
}

TEST(Llo, given_f32_specials_expect_bits_kept) {
  Volume v({5, 4, 3}, VoxelType::kF32);
  auto f32 = v.voxels<float>();
  for (size_t i = 0; i < f32.size(); ++i) f32[i] = 1.5f;
  f32[3] = -0.0f;
  f32[7] = std::numeric_limits<float>::quiet_NaN();
  f32[9] = std::numeric_limits<float>::infinity();
  auto f = Forest::make(v.dims(), 2, 0);
  auto leaves = build_llo(v, *f, {});
  ASSERT_TRUE(leaves.ok());
  Volume back;
  ASSERT_TRUE(reconstruct_llo(*f, VoxelType::kF32, *leaves, 0, back).ok());
  EXPECT_EQ(std::memcmp(back.bytes().data(), v.bytes().data(), v.byte_size()), 0);
}

TEST(Llo, given_max_error_expect_every_voxel_within_it_and_fewer_leaves) {
  for (VoxelType type : {VoxelType::kU8, VoxelType::kU16, VoxelType::kI16, VoxelType::kF32}) {
    const Volume v = phantom_step(v4d::PhantomKind::kHeart, type, {48, 40, 24});
    auto f = Forest::make(v.dims(), 5, 1);
    const double bound = 0.02 * v4d::phantom_full_scale(type);
    BuildOptions o;
    o.max_error = bound;
    auto lossy = build_llo(v, *f, o);
    auto exact = build_llo(v, *f, {});
    ASSERT_TRUE(lossy.ok() && exact.ok());
    EXPECT_LT(lossy->size(), exact->size()) << v4d::voxel_type_name(type);
    Volume back;
    ASSERT_TRUE(reconstruct_llo(*f, type, *lossy, 0, back).ok());
    auto e = v4d::compare_volumes(v, back);
    ASSERT_TRUE(e.ok());
    EXPECT_LE(e->max_abs_error, bound) << v4d::voxel_type_name(type);
  }
}

TEST(Llo, given_variance_threshold_expect_no_homogeneous_leaf_above_it) {
  const Volume v = phantom_step(v4d::PhantomKind::kAbdomen, VoxelType::kU16, {32, 32, 16});
  auto f = Forest::make(v.dims(), 4, 1);
  BuildOptions o;
  o.max_error = 200;
  o.variance_threshold = 50;
  auto leaves = build_llo(v, *f, o);
  ASSERT_TRUE(leaves.ok());
  for (const Leaf& l : *leaves) {
    if (l.kind == LeafKind::kHomogeneous) {
      EXPECT_LE(l.variance, 50.0);
    }
  }
}

TEST(Llo, given_noise_in_an_anisotropic_volume_expect_no_more_voxels_stored_than_the_volume_has) {
  Volume v({256, 256, 12}, VoxelType::kU16);
  uint32_t x = 1;
  for (auto& s : v.voxels<uint16_t>()) s = static_cast<uint16_t>((x = x * 1664525u + 1013904223u) >> 20);
  auto f = Forest::make(v.dims(), 5, 1);
  auto leaves = build_llo(v, *f, {});
  ASSERT_TRUE(leaves.ok());
  uint64_t stored = 0;
  for (const Leaf& l : *leaves) stored += l.voxels.size();
  EXPECT_LE(stored, v.byte_size());
  EXPECT_GE(stored, v.byte_size() * 99 / 100) << "noise leaves nothing homogeneous";
}

TEST(Llo, given_bad_input_expect_invalid_argument) {
  const Volume v({8, 8, 8}, VoxelType::kU8);
  auto f = Forest::make({8, 8, 4}, 3, 0);
  EXPECT_EQ(build_llo(v, *f, {}).status().code(), v4d::ErrorCode::kInvalidArgument);
  auto g = Forest::make(v.dims(), 3, 0);
  BuildOptions o;
  o.max_error = -1;
  EXPECT_EQ(build_llo(v, *g, o).status().code(), v4d::ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace dllo
