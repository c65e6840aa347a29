#include "v4d/volume.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>

#include "v4d/byte_buffer.h"
#include "v4d/large_allocation.h"
#include "v4d/volume_sequence.h"

namespace v4d {
namespace {

TEST(VoxelType, names_and_sizes_round_trip) {
  for (VoxelType t : kAllVoxelTypes) {
    EXPECT_EQ(*parse_voxel_type(voxel_type_name(t)), t);
    EXPECT_TRUE(is_valid_voxel_type(static_cast<uint8_t>(t)));
  }
  EXPECT_EQ(voxel_size(VoxelType::kU8), 1u);
  EXPECT_EQ(voxel_size(VoxelType::kI16), 2u);
  EXPECT_EQ(voxel_size(VoxelType::kF32), 4u);
  EXPECT_EQ(voxel_size(VoxelType::kI32), 4u);
  EXPECT_EQ(voxel_size(VoxelType::kU32), 4u);
  EXPECT_EQ(voxel_size(VoxelType::kF64), 8u);
  EXPECT_EQ(static_cast<int>(VoxelType::kI32), 5);  // written into files: never renumber
  EXPECT_EQ(static_cast<int>(VoxelType::kU32), 6);
  EXPECT_EQ(static_cast<int>(VoxelType::kF64), 7);
  EXPECT_EQ(parse_voxel_type("i64").status().code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(is_valid_voxel_type(0));
  EXPECT_FALSE(is_valid_voxel_type(8));
}

TEST(VoxelType, given_values_of_the_new_types_expect_exact_range_checks) {
  EXPECT_TRUE(is_voxel_value(-2147483648.0, VoxelType::kI32));
  EXPECT_FALSE(is_voxel_value(2147483648.0, VoxelType::kI32));
  EXPECT_TRUE(is_voxel_value(4294967295.0, VoxelType::kU32));
  EXPECT_FALSE(is_voxel_value(4294967296.0, VoxelType::kU32));
  EXPECT_FALSE(is_voxel_value(-1.0, VoxelType::kU32));
  EXPECT_FALSE(is_voxel_value(0.5, VoxelType::kI32));
  EXPECT_TRUE(is_voxel_value(1e300, VoxelType::kF64));
  EXPECT_FALSE(is_voxel_value(std::numeric_limits<double>::infinity(), VoxelType::kF64));
  EXPECT_FALSE(is_voxel_value(std::nan(""), VoxelType::kF64));
}

TEST(MaxAbs, given_doubles_whose_difference_rounds_expect_the_exact_answer) {
  // 2^53 + 2 − (−0.5) = 2^53 + 2.5 rounds to 2^53 + 2: a plain check would pass bound 2^53 + 2.
  const double big = 9007199254740994.0;  // 2^53 + 2
  EXPECT_FALSE(within_max_abs(big, -0.5, big));
  EXPECT_GT(abs_difference_up(big, -0.5), big);
  EXPECT_TRUE(within_max_abs(big, 0.0, big));
  // 1 − 2^-60: fabs(1 − 2^-60) rounds to 1.
  EXPECT_FALSE(within_max_abs(1.0, -std::ldexp(1.0, -60), 1.0));
  EXPECT_TRUE(within_max_abs(1.0, std::ldexp(1.0, -60), 1.0));
  EXPECT_TRUE(within_max_abs(-1.0, std::ldexp(1.0, -60), 1.0 + std::ldexp(1.0, -52)));
  EXPECT_FALSE(within_max_abs(-1.0, std::ldexp(1.0, -60), 1.0));
  EXPECT_FALSE(within_max_abs(std::nan(""), 0.0, 1e300));
  EXPECT_FALSE(within_max_abs(1e308, -1e308, 1e308));  // the difference overflows
  EXPECT_TRUE(within_max_abs(-0.0, 0.0, 0.0));
  EXPECT_EQ(abs_difference_up(3.0, 1.0), 2.0);
}

TEST(Units, names_round_trip) {
  for (int u = 0; u <= 3; ++u) {
    auto unit = static_cast<SpatialUnit>(u);
    EXPECT_EQ(*parse_spatial_unit(spatial_unit_name(unit)), unit);
  }
  for (int u = 0; u <= 6; ++u) {
    auto unit = static_cast<TimeUnit>(u);
    EXPECT_EQ(*parse_time_unit(time_unit_name(unit)), unit);
  }
}

TEST(VolumeInfo, given_defaults_expect_valid) { EXPECT_TRUE(VolumeInfo{}.validate().ok()); }

TEST(VolumeInfo, given_bad_fields_expect_rejected) {
  VolumeInfo zero_dim;
  zero_dim.dims = {0, 4, 4};
  EXPECT_EQ(zero_dim.validate().code(), ErrorCode::kInvalidArgument);

  VolumeInfo huge;
  huge.dims = {UINT32_MAX, UINT32_MAX, UINT32_MAX};  // 2^96 voxels: the product overflows
  EXPECT_EQ(huge.validate().code(), ErrorCode::kLimitExceeded);

  VolumeInfo bad_spacing;
  bad_spacing.spacing = {1, 0, 1};
  EXPECT_FALSE(bad_spacing.validate().ok());
  bad_spacing.spacing = {1, std::nan(""), 1};
  EXPECT_FALSE(bad_spacing.validate().ok());

  VolumeInfo bad_affine;
  bad_affine.voxel_to_world[1][3] = INFINITY;
  EXPECT_FALSE(bad_affine.validate().ok());

  VolumeInfo bad_time;
  bad_time.time_step = -1;
  EXPECT_FALSE(bad_time.validate().ok());

  VolumeInfo bad_unit;
  bad_unit.time_unit = static_cast<TimeUnit>(7);
  EXPECT_FALSE(bad_unit.validate().ok());
  bad_unit.time_unit = TimeUnit::kSecond;
  bad_unit.spatial_unit = static_cast<SpatialUnit>(4);
  EXPECT_FALSE(bad_unit.validate().ok());
}

TEST(Volume, stores_x_fastest) {
  Volume v(Dims{3, 2, 2}, VoxelType::kU16);
  EXPECT_EQ(v.byte_size(), 24u);
  EXPECT_EQ(v.index(1, 0, 0), 1u);
  EXPECT_EQ(v.index(0, 1, 0), 3u);
  EXPECT_EQ(v.index(2, 1, 1), 11u);
  v.voxels<uint16_t>()[v.index(2, 1, 1)] = 65535;
  EXPECT_EQ(v.value_at(11), 65535.0);
  EXPECT_EQ(v.value_at(0), 0.0);
}

TEST(Volume, given_untrusted_dims_expect_allocate_to_refuse_instead_of_crashing) {
  EXPECT_EQ(Volume::allocate({1u << 20, 1u << 20, 1u << 20}, VoxelType::kF32, 1u << 30).status().code(),
            ErrorCode::kLimitExceeded);
  EXPECT_EQ(Volume::allocate({UINT32_MAX, UINT32_MAX, UINT32_MAX}, VoxelType::kU8, UINT64_MAX)
                .status()
                .code(),
            ErrorCode::kLimitExceeded);
  EXPECT_EQ(Volume::allocate({0, 1, 1}, VoxelType::kU8, 100).status().code(),
            ErrorCode::kInvalidArgument);
  auto ok = Volume::allocate({4, 4, 4}, VoxelType::kI16, 128);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok->byte_size(), 128u);
}

TEST(Volume, given_reshape_expect_new_shape) {
  Volume v(Dims{4, 4, 4}, VoxelType::kF32);
  v.reshape(Dims{2, 2, 2}, VoxelType::kU8);
  EXPECT_EQ(v.byte_size(), 8u);
  EXPECT_EQ(v.type(), VoxelType::kU8);
}

TEST(VolumeDeathTest, given_wrong_typed_view_expect_abort) {
  Volume v(Dims{2, 2, 2}, VoxelType::kU8);
  EXPECT_DEATH((void)v.voxels<float>(), "on a u8 volume");
}

TEST(InMemorySequence, given_mismatched_step_expect_rejected) {
  VolumeInfo info;
  info.dims = {2, 2, 2};
  std::vector<Volume> steps;
  steps.emplace_back(Dims{2, 2, 3}, VoxelType::kU16);
  EXPECT_EQ(InMemorySequence::create(info, std::move(steps)).status().code(),
            ErrorCode::kInvalidArgument);
}

TEST(InMemorySequence, given_step_out_of_range_expect_not_found) {
  VolumeInfo info;
  info.dims = {2, 2, 2};
  std::vector<Volume> steps;
  steps.emplace_back(Dims{2, 2, 2}, VoxelType::kU16);
  auto seq = InMemorySequence::create(info, std::move(steps));
  ASSERT_TRUE(seq.ok());
  Volume out;
  EXPECT_TRUE((*seq)->read_step(0, out).ok());
  EXPECT_EQ((*seq)->read_step(1, out).code(), ErrorCode::kNotFound);
}

TEST(CheckFinite, given_nan_expect_error_naming_step_and_voxel) {
  Volume v(Dims{3, 3, 3}, VoxelType::kF32);
  v.voxels<float>()[v.index(2, 1, 0)] = std::nanf("");
  Status s = check_finite(v, 4, ReadOptions{});
  EXPECT_EQ(s.code(), ErrorCode::kUnsupported);
  EXPECT_NE(s.message().find("NaN voxel at (2, 1, 0) of step 4"), std::string::npos) << s.message();
  ReadOptions allow;
  allow.allow_non_finite = true;
  EXPECT_TRUE(check_finite(v, 4, allow).ok());
}

}  // namespace
}  // namespace v4d

namespace v4d {
namespace {

// Whole volumes go on 2 MiB-aligned memory (huge pages where the OS has them); smaller buffers
// through the ordinary allocator. Both keep their bytes through growth and are freed the way
// they were allocated (the sanitizer build checks the pairing).
TEST(ByteBuffer, given_volume_sized_buffer_expect_huge_page_aligned_and_contents_kept) {
  ByteBuffer small(1000);
  small[999] = 7;
  ByteBuffer large;
  large.resize(kLargeAllocationBytes - 1);  // just under: ordinary allocation
  large[0] = 1;
  large.resize(kLargeAllocationBytes + 3);  // grows onto huge pages, copying what it held
  EXPECT_EQ(reinterpret_cast<uintptr_t>(large.data()) % kHugePageBytes, 0u);
  EXPECT_EQ(large[0], 1);
  large.back() = 9;
  ByteBuffer copy = large;
  EXPECT_EQ(copy.back(), 9);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(copy.data()) % kHugePageBytes, 0u);
  large.clear();
  large.shrink_to_fit();
  EXPECT_EQ(small[999], 7);
  Volume volume(Dims{256, 256, 128}, VoxelType::kU16);  // 16 MiB
  EXPECT_EQ(reinterpret_cast<uintptr_t>(volume.bytes().data()) % kHugePageBytes, 0u);
  EXPECT_EQ(volume.voxels<uint16_t>()[volume.voxel_count() - 1], 0);  // zero-filled, as documented
}

}  // namespace
}  // namespace v4d
