// Round trips of the real NIfTI files Debian's python3-nibabel ships (fetched by the
// fetch_real_data fixture). Missing files fail the tests: they never skip.
#include <gtest/gtest.h>

#include <filesystem>

#include "test_util.h"
#include "v4d/nifti_io.h"
#include "v4d/sequence_io.h"

namespace v4d {
namespace {

using testing::TempDir;

const std::filesystem::path kRealData = V4D_REAL_DATA_DIR;

struct RealFile {
  const char* name;
  uint32_t steps;
  VoxelType type;
  bool has_nan = false;  // real data with NaN voxels (SPM writes NaN outside the brain)
};

// Every voxel of every step, read by v4d itself: bit-exact, NaN payloads included.
std::vector<Volume> all_steps(VolumeSequence& seq) {
  std::vector<Volume> steps(seq.step_count());
  for (uint32_t t = 0; t < seq.step_count(); ++t) {
    Status s = seq.read_step(t, steps[t]);
    EXPECT_TRUE(s.ok()) << s.to_string();
  }
  return steps;
}

class RealNifti : public ::testing::TestWithParam<RealFile> {};

TEST_P(RealNifti, given_real_file_expect_bit_exact_round_trip_with_geometry) {
  const RealFile& f = GetParam();
  const auto original = kRealData / f.name;
  ASSERT_TRUE(std::filesystem::exists(original))
      << original << " is missing: run conformance/data/fetch-real-data";
  if (f.has_nan) {
    auto strict = open_nifti(original);
    ASSERT_TRUE(strict.ok());
    Volume v;
    EXPECT_EQ((*strict)->read_step(0, v).code(), ErrorCode::kUnsupported) << "NaN is refused by default";
  }
  ReadOptions options;
  options.allow_non_finite = f.has_nan;
  auto seq = open_nifti(original, options);
  ASSERT_TRUE(seq.ok()) << seq.status().to_string();
  EXPECT_EQ((*seq)->step_count(), f.steps);
  EXPECT_EQ((*seq)->info().type, f.type);
  const auto voxels = all_steps(**seq);

  TempDir dir;
  const bool gz = std::string(f.name).ends_with(".gz");
  const std::string copy = gz ? "copy.nii.gz" : "copy.nii";
  Status written = write_nifti(**seq, dir / copy);
  ASSERT_TRUE(written.ok()) << written.to_string();
  testing::expect_same_nifti(original, dir / copy);
  auto copied = open_nifti(dir / copy, options);
  ASSERT_TRUE(copied.ok());
  EXPECT_TRUE(all_steps(**copied) == voxels) << "voxels differ after the round trip";

  // Through raw + JSON and back again: still the same header and voxels.
  ASSERT_TRUE(write_sequence(**seq, dir / "raw.json").ok());
  auto raw = open_sequence(dir / "raw.json", options);
  ASSERT_TRUE(raw.ok()) << raw.status().to_string();
  EXPECT_TRUE((*raw)->info() == (*seq)->info());
  EXPECT_TRUE(all_steps(**raw) == voxels);
  ASSERT_TRUE(write_sequence(**raw, dir / ("again-" + copy)).ok());
  testing::expect_same_nifti(original, dir / ("again-" + copy));
}

INSTANTIATE_TEST_SUITE_P(
    NibabelTestData, RealNifti,
    ::testing::Values(RealFile{"example4d.nii.gz", 2, VoxelType::kI16},       // 4D fMRI, extensions
                      RealFile{"example_nifti2.nii.gz", 2, VoxelType::kI16},  // NIfTI-2
                      RealFile{"functional.nii", 20, VoxelType::kI16},        // 4D, big-endian
                      RealFile{"anatomical.nii", 1, VoxelType::kI16},         // 3D, big-endian
                      RealFile{"reoriented_anat_moved.nii", 1, VoxelType::kF32},
                      RealFile{"resampled_anat_moved.nii", 1, VoxelType::kF32, true},
                      RealFile{"standard.nii.gz", 1, VoxelType::kU8}),        // sform only
    [](const auto& param_info) {
      std::string name = param_info.param.name;
      for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return name;
    });

TEST(RealNiftiRejected, given_cifti_matrix_expect_unsupported_not_a_crash) {
  const auto path = kRealData / "row_major.dconn.nii";
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing";
  auto seq = open_nifti(path);
  ASSERT_FALSE(seq.ok());
  EXPECT_EQ(seq.status().code(), ErrorCode::kUnsupported) << seq.status().to_string();
}

TEST(RealNiftiGeometry, example4d_matches_what_nibabel_reports) {
  auto seq = open_nifti(kRealData / "example4d.nii.gz");
  ASSERT_TRUE(seq.ok());
  const VolumeInfo& info = (*seq)->info();
  EXPECT_EQ(info.dims, (Dims{128, 96, 24}));
  EXPECT_FLOAT_EQ(static_cast<float>(info.spacing[2]), 2.199999f);
  EXPECT_EQ(info.time_step, 2000.0);
  EXPECT_EQ(info.time_unit, TimeUnit::kSecond);
  EXPECT_EQ(info.spatial_unit, SpatialUnit::kMillimetre);
  EXPECT_NEAR(info.voxel_to_world[0][0], -2.0, 1e-6);
  EXPECT_NEAR(info.voxel_to_world[0][3], 117.8551, 1e-3);
}

}  // namespace
}  // namespace v4d
