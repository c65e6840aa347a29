// The real NIfTI files Debian's python3-nibabel ships, through MVD: lossless is bit-exact with the
// whole header kept (written back to NIfTI it is the same file to libnifti), and max-abs holds its
// bound on every voxel. Missing files fail the tests: they never skip.
#include <gtest/gtest.h>

#include <cmath>

#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "test_util.h"
#include "v4d/metrics.h"
#include "v4d/nifti_io.h"

namespace {

const std::filesystem::path kRealData = V4D_REAL_DATA_DIR;

struct RealFile {
  const char* name;
  bool has_nan;
};

class RealNiftiThroughMvd : public ::testing::TestWithParam<RealFile> {};

TEST_P(RealNiftiThroughMvd, given_real_file_expect_lossless_bit_exact_and_bounded_lossy) {
  const RealFile& f = GetParam();
  const auto original = kRealData / f.name;
  ASSERT_TRUE(std::filesystem::exists(original)) << original << " is missing: run conformance/data/fetch-real-data";
  v4d::ReadOptions read;
  read.allow_non_finite = f.has_nan;
  auto source = v4d::open_nifti(original, read);
  ASSERT_TRUE(source.ok()) << source.status().to_string();
  auto input = v4d::read_all(**source);
  ASSERT_TRUE(input.ok());
  v4d::testing::TempDir dir;

  mvd::EncoderOptions lossless;
  lossless.block = {8, 8, 8};
  lossless.gov_length = 4;
  ASSERT_TRUE(mvd::encode(**input, dir / "l.mvd", lossless).ok());
  auto decoded = mvd::open_sequence(dir / "l.mvd");
  ASSERT_TRUE(decoded.ok()) << decoded.status().to_string();
  EXPECT_TRUE((*decoded)->info() == (*input)->info()) << "geometry and metadata survive";
  v4d::Volume v;
  for (uint32_t t = 0; t < (*input)->step_count(); ++t) {
    ASSERT_TRUE((*decoded)->read_step(t, v).ok());
    EXPECT_TRUE(v == (*input)->step(t)) << f.name << " step " << t;
  }
  const std::string back = std::string("back-") + f.name;
  ASSERT_TRUE(v4d::write_nifti(**decoded, dir / back).ok());
  v4d::testing::expect_same_nifti(original, dir / back);

  // Max-abs at 1% of the value range.
  v4d::ErrorAccumulator range;
  for (uint32_t t = 0; t < (*input)->step_count(); ++t) (void)range.add((*input)->step(t), (*input)->step(t));
  mvd::EncoderOptions lossy = lossless;
  lossy.mode = mvd::ErrorMode::kMaxAbs;
  const v4d::ErrorStats r = range.stats();
  lossy.error_bound = 0.01 * (r.ref_max - r.ref_min);
  if (f.has_nan) {
    EXPECT_EQ(mvd::encode(**input, dir / "q.mvd", lossy).code(), v4d::ErrorCode::kInvalidArgument)
        << "NaN voxels cannot be bounded";
    return;
  }
  mvd::EncodeStats stats;
  ASSERT_TRUE(mvd::encode(**input, dir / "q.mvd", lossy, &stats).ok());
  auto q = mvd::open_sequence(dir / "q.mvd");
  ASSERT_TRUE(q.ok());
  const bool integer = (*input)->info().type != v4d::VoxelType::kF32;
  const double bound = integer ? std::floor(lossy.error_bound) : lossy.error_bound;
  for (uint32_t t = 0; t < (*input)->step_count(); ++t) {
    ASSERT_TRUE((*q)->read_step(t, v).ok());
    auto err = v4d::compare_volumes((*input)->step(t), v);
    ASSERT_TRUE(err.ok());
    EXPECT_LE(err->max_abs_error, bound) << f.name << " step " << t;
  }
  EXPECT_LE(stats.max_abs_error, bound);
}

INSTANTIATE_TEST_SUITE_P(NibabelTestData, RealNiftiThroughMvd,
                         ::testing::Values(RealFile{"example4d.nii.gz", false}, RealFile{"example_nifti2.nii.gz", false},
                                           RealFile{"functional.nii", false}, RealFile{"anatomical.nii", false},
                                           RealFile{"reoriented_anat_moved.nii", false},
                                           RealFile{"resampled_anat_moved.nii", true},
                                           RealFile{"standard.nii.gz", false}),
                         [](const auto& param_info) {
                           std::string name = param_info.param.name;
                           for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return name;
                         });

}  // namespace
