#include "v4d/phantom.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "v4d/metrics.h"

namespace v4d {
namespace {

std::vector<Volume> render(PhantomOptions options) {
  auto seq = make_phantom(options);
  EXPECT_TRUE(seq.ok()) << seq.status().to_string();
  std::vector<Volume> steps((*seq)->step_count());
  for (uint32_t t = 0; t < steps.size(); ++t) EXPECT_TRUE((*seq)->read_step(t, steps[t]).ok());
  return steps;
}

PhantomOptions small(PhantomKind kind) {
  PhantomOptions o;
  o.kind = kind;
  o.dims = {48, 40, 24};
  o.steps = 10;
  return o;
}

// Fraction of voxels whose value differs between two steps by more than `tolerance`.
double changed_fraction(const Volume& a, const Volume& b, double tolerance) {
  uint64_t changed = 0;
  for (uint64_t i = 0; i < a.voxel_count(); ++i) {
    changed += std::fabs(a.value_at(i) - b.value_at(i)) > tolerance;
  }
  return static_cast<double>(changed) / static_cast<double>(a.voxel_count());
}

double zero_fraction(const Volume& v) {
  uint64_t zeros = 0;
  for (uint64_t i = 0; i < v.voxel_count(); ++i) zeros += v.value_at(i) == 0.0;
  return static_cast<double>(zeros) / static_cast<double>(v.voxel_count());
}

class EveryPhantom : public ::testing::TestWithParam<PhantomKind> {};

TEST_P(EveryPhantom, given_same_seed_expect_same_voxels_whatever_the_thread_count) {
  PhantomOptions o = small(GetParam());
  ThreadPool one(1), three(3);
  o.pool = &one;
  const auto a = render(o);
  o.pool = &three;
  const auto b = render(o);
  ASSERT_EQ(a.size(), b.size());
  for (size_t t = 0; t < a.size(); ++t) EXPECT_TRUE(a[t] == b[t]) << "step " << t;
  o.seed = 2;
  EXPECT_FALSE(render(o)[0] == a[0]) << "another seed gives other noise";
}

TEST_P(EveryPhantom, given_each_voxel_type_expect_values_in_range) {
  for (VoxelType type : {VoxelType::kU8, VoxelType::kU16, VoxelType::kI16, VoxelType::kF32}) {
    PhantomOptions o = small(GetParam());
    o.type = type;
    o.steps = 2;
    const auto steps = render(o);
    ErrorAccumulator range;
    range.add(steps[1], steps[1]).ok();
    const ErrorStats s = range.stats();
    EXPECT_GE(s.ref_min, 0.0) << voxel_type_name(type);
    EXPECT_LE(s.ref_max, phantom_full_scale(type)) << voxel_type_name(type);
    EXPECT_GT(s.ref_max, 0.3 * phantom_full_scale(type)) << voxel_type_name(type);
  }
}

INSTANTIATE_TEST_SUITE_P(AllKinds, EveryPhantom,
                         ::testing::Values(PhantomKind::kVessels, PhantomKind::kHeart,
                                           PhantomKind::kAbdomen),
                         [](const auto& param_info) { return std::string(phantom_kind_name(param_info.param)); });

TEST(VesselsPhantom, has_empty_background_and_changes_only_in_the_vessels) {
  PhantomOptions o = small(PhantomKind::kVessels);
  o.noise = 0;  // without noise, only the bolus changes
  const auto steps = render(o);
  EXPECT_GT(zero_fraction(steps[0]), 0.3) << "outside the head is exactly 0";
  EXPECT_EQ(steps[0].value_at(0), 0.0);
  const double changed = changed_fraction(steps[2], steps[5], 0.0);
  EXPECT_GT(changed, 0.0005) << "the bolus moves";
  EXPECT_LT(changed, 0.05) << "and nothing else does";
  // With the default noise the background is still exactly empty.
  const auto noisy = render(small(PhantomKind::kVessels));
  EXPECT_EQ(zero_fraction(noisy[3]), zero_fraction(steps[3]));
}

TEST(HeartPhantom, recurs_with_its_period) {
  PhantomOptions o = small(PhantomKind::kHeart);
  o.noise = 0;
  o.steps = 12;
  o.period_steps = 4;
  const auto steps = render(o);
  EXPECT_TRUE(steps[1] == steps[5]);
  EXPECT_TRUE(steps[2] == steps[10]);
  EXPECT_GT(changed_fraction(steps[0], steps[2], 0.0), 0.005) << "it beats";
  EXPECT_GT(zero_fraction(steps[0]), 0.1) << "empty outside the body";
}

TEST(AbdomenPhantom, changes_everywhere_and_has_no_empty_background) {
  const auto steps = render(small(PhantomKind::kAbdomen));
  EXPECT_LT(zero_fraction(steps[0]), 0.01);
  EXPECT_GT(changed_fraction(steps[0], steps[1], 0.0), 0.9);
}

TEST(Phantom, given_bad_options_expect_invalid_argument) {
  PhantomOptions o;
  o.steps = 0;
  EXPECT_EQ(make_phantom(o).status().code(), ErrorCode::kInvalidArgument);
  o = PhantomOptions{};
  o.dims = {0, 1, 1};
  EXPECT_EQ(make_phantom(o).status().code(), ErrorCode::kInvalidArgument);
  o = PhantomOptions{};
  o.period_steps = 0;
  EXPECT_EQ(make_phantom(o).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(parse_phantom_kind("lung").status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(*parse_phantom_kind("heart"), PhantomKind::kHeart);
}

TEST(Phantom, given_geometry_expect_world_origin_at_the_centre) {
  PhantomOptions o = small(PhantomKind::kHeart);
  auto seq = make_phantom(o);
  ASSERT_TRUE(seq.ok());
  const Affine& a = (*seq)->info().voxel_to_world;
  EXPECT_DOUBLE_EQ(a[0][3], -23.5);
  EXPECT_DOUBLE_EQ(a[2][3], -11.5);
  EXPECT_EQ((*seq)->info().metadata.at("phantom.kind"), "heart");
}

}  // namespace
}  // namespace v4d
