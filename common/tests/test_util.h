// Helpers shared by the common/ tests.
#ifndef V4D_COMMON_TESTS_TEST_UTIL_H_
#define V4D_COMMON_TESTS_TEST_UTIL_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "v4d/volume_sequence.h"

namespace v4d::testing {

// A fresh, empty folder under the system temp folder, removed with everything in it on
// destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  // Names of the entries in the folder (to check that no temporary file was left behind).
  std::vector<std::string> entries() const;

 private:
  std::filesystem::path path_;
};

// A small sequence with every voxel distinct-ish and a non-trivial geometry: rotated affine,
// anisotropic spacing, scaling, TR in ms, free-form metadata.
std::unique_ptr<InMemorySequence> make_test_sequence(VoxelType type, Dims dims, uint32_t steps);

// n bytes, half runs of small values and half pseudo-random: compressible, not trivially.
std::vector<uint8_t> half_compressible_bytes(size_t n, uint32_t seed);
std::vector<uint8_t> read_bytes(const std::filesystem::path& path);
void write_bytes(const std::filesystem::path& path, const std::vector<uint8_t>& bytes);

}  // namespace v4d::testing

namespace v4d::testing {
// Reads both files with libnifti (header + data, converted to native byte order) and expects the
// same dims, datatype, pixdim, units, qform/sform (codes, parameters, matrices), scaling,
// calibration, intent, slice timing, descrip and extensions, and bit-identical voxels.
void expect_same_nifti(const std::filesystem::path& expected, const std::filesystem::path& actual);
}  // namespace v4d::testing

#endif  // V4D_COMMON_TESTS_TEST_UTIL_H_
