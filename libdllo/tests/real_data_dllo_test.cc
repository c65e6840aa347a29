// The real NIfTI files Debian's python3-nibabel ships, through DLLO (test_util.h says what is
// checked). Missing files fail the tests: they never skip.
#include <gtest/gtest.h>

#include "dllo/encoder.h"
#include "dllo/reader.h"
#include "test_util.h"

namespace {

const std::filesystem::path kRealData = V4D_REAL_DATA_DIR;

class RealNiftiThroughDllo : public ::testing::TestWithParam<v4d::testing::RealNiftiFile> {};

TEST_P(RealNiftiThroughDllo, given_real_file_expect_lossless_bit_exact_and_bounded_lossy) {
  v4d::testing::RoundTripCodec dllo_codec;
  dllo_codec.extension = ".dllo";
  dllo_codec.encode = [](v4d::VolumeSequence& input, const std::filesystem::path& out, double max_abs) {
    dllo::EncoderOptions o;
    o.gov_length = 4;
    if (max_abs >= 0) {
      o.mode = dllo::ErrorMode::kMaxAbs;
      o.error_bound = max_abs;
    }
    return dllo::encode(input, out, o);
  };
  dllo_codec.open = [](const std::filesystem::path& p) { return dllo::open_sequence(p); };
  v4d::testing::expect_real_file_round_trip(kRealData / GetParam().name, GetParam().has_nan, dllo_codec);
}

INSTANTIATE_TEST_SUITE_P(NibabelTestData, RealNiftiThroughDllo, ::testing::ValuesIn(v4d::testing::real_nifti_files()),
                         [](const auto& param) { return v4d::testing::real_file_test_name(param.param); });

}  // namespace
