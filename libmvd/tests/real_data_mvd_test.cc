// The real NIfTI files Debian's python3-nibabel ships, through MVD (test_util.h says what is
// checked). Missing files fail the tests: they never skip.
#include <gtest/gtest.h>

#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "test_util.h"

namespace {

const std::filesystem::path kRealData = V4D_REAL_DATA_DIR;

class RealNiftiThroughMvd : public ::testing::TestWithParam<v4d::testing::RealNiftiFile> {};

TEST_P(RealNiftiThroughMvd, given_real_file_expect_lossless_bit_exact_and_bounded_lossy) {
  v4d::testing::RoundTripCodec mvd_codec;
  mvd_codec.extension = ".mvd";
  mvd_codec.encode = [](v4d::VolumeSequence& input, const std::filesystem::path& out, double max_abs) {
    mvd::EncoderOptions o;
    o.block = {8, 8, 8};
    o.gov_length = 4;
    if (max_abs >= 0) {
      o.mode = mvd::ErrorMode::kMaxAbs;
      o.error_bound = max_abs;
    }
    return mvd::encode(input, out, o);
  };
  mvd_codec.open = [](const std::filesystem::path& p) { return mvd::open_sequence(p); };
  v4d::testing::expect_real_file_round_trip(kRealData / GetParam().name, GetParam().has_nan, mvd_codec);
}

INSTANTIATE_TEST_SUITE_P(NibabelTestData, RealNiftiThroughMvd, ::testing::ValuesIn(v4d::testing::real_nifti_files()),
                         [](const auto& param) { return v4d::testing::real_file_test_name(param.param); });

}  // namespace
