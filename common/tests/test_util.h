// Helpers shared by the common/ tests.
#ifndef V4D_COMMON_TESTS_TEST_UTIL_H_
#define V4D_COMMON_TESTS_TEST_UTIL_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "v4d/byte_source.h"
#include "v4d/phantom.h"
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

// Steps of a voxel type of MVD 1.3 / DLLO 1.1 that reach the arithmetic's edges, with slow
// changes over time so that blocks share and deltas stay small: i32 and u32 a smooth field over
// the whole range plus blocks at the type's extremes; f64 a smooth field scaled up to 2^60,
// blocks of tiny, subnormal and ±huge values, and exact powers of two. With `specials`, f64
// also holds NaNs with payloads, ±inf and −0.0 (lossless only). Finite otherwise.
std::vector<Volume> extreme_steps(VoxelType type, Dims dims, uint32_t steps, bool specials = false);
// Voxels of `decoded` whose exact |decoded − original| exceeds `bound` (within_max_abs), or
// whose NaN-ness differs.
uint64_t voxels_beyond_bound(const Volume& original, const Volume& decoded, double bound);

// A small sequence with every voxel distinct-ish and a non-trivial geometry: rotated affine,
// anisotropic spacing, scaling, TR in ms, free-form metadata.
std::unique_ptr<InMemorySequence> make_test_sequence(VoxelType type, Dims dims, uint32_t steps);

// The tiny-file cases: 1x1x1x1 and 2x2x2x1 volumes of every voxel type, with and without the
// metadata entries a NIfTI input carries. A file of one costs raw_bytes, metadata_bytes (8 bytes
// an entry plus its key and value) and a fixed cost of its format (README.md states them).
struct TinyVolumeCase {
  std::string name;
  std::unique_ptr<InMemorySequence> sequence;
  uint64_t raw_bytes = 0, metadata_bytes = 0;
};
std::vector<TinyVolumeCase> tiny_volume_cases();

// f32 steps with NaN and ±Inf voxels added: a slab of NaN (with its own payload) that stays
// put, and NaN / +Inf / -Inf points that move from step to step.
std::vector<Volume> with_non_finite_voxels(std::vector<Volume> steps);
// A lossy mode's promise for them (f32 or f64 steps): every non-finite input voxel decodes bit
// for bit, every finite one within max_error, exactly (infinity: not checked).
void expect_non_finite_kept(const std::vector<Volume>& original, const std::vector<Volume>& decoded, double max_error);

// A built-in phantom (v4d/phantom.h); noise < 0 is the kind's default. Fails the test (and
// returns nullptr) if the options are refused.
std::unique_ptr<VolumeSequence> make_test_phantom(PhantomKind kind, Dims dims, uint32_t steps, double noise = -1);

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

namespace v4d::testing {

// The real NIfTI files conformance/data/fetch-real-data fetches from Debian's python3-nibabel.
struct RealNiftiFile {
  const char* name;
  bool has_nan;
};
const std::vector<RealNiftiFile>& real_nifti_files();
// A gtest parameter name for one of them ("example4d_nii_gz").
std::string real_file_test_name(const RealNiftiFile& file);

// A container format as the real-file tests see it: encode a sequence losslessly (max_abs < 0)
// or within a max-abs bound, and open the result as a sequence.
struct RoundTripCodec {
  std::function<Status(VolumeSequence& input, const std::filesystem::path& out, double max_abs)> encode;
  std::function<Result<std::unique_ptr<VolumeSequence>>(const std::filesystem::path&)> open;
  std::string extension;  // ".mvd", ".dllo"
};

// One of the real NIfTI files Debian's python3-nibabel ships (`has_nan`: it holds NaN voxels),
// through `codec`: lossless is bit-exact with the whole header kept (written back to NIfTI it is
// the same file to libnifti), and max-abs at 1 % of the value range holds on every voxel (NaN
// voxels: bit for bit). A missing file fails: it never skips.
void expect_real_file_round_trip(const std::filesystem::path& original, bool has_nan, const RoundTripCodec& codec);

// Both formats' FileHeader holds its size (u32) at byte 12 and a CRC-32 of the rest in its last
// 4 bytes: re-sealed after a test edits a field, the file reaches the checks behind the CRC.
std::vector<uint8_t> reseal_file_header(std::vector<uint8_t> bytes);

// Every code 0..255 in the FileHeader's voxel_type byte (byte 32 in both formats), resealed: a
// code outside the listed types is kCorrupt naming the field; a listed one opens or fails, and
// what opens decodes or fails, never crashing.
template <class Reader>
void expect_every_voxel_type_code_refused_or_read(const std::vector<uint8_t>& file) {
  for (int type = 0; type <= 255; ++type) {
    auto damaged = file;
    damaged[32] = static_cast<uint8_t>(type);
    auto r = Reader::open(make_memory_source(reseal_file_header(std::move(damaged))));
    if (!is_valid_voxel_type(static_cast<uint8_t>(type))) {
      ASSERT_FALSE(r.ok());
      EXPECT_EQ(r.status().code(), ErrorCode::kCorrupt);
      EXPECT_EQ(r.status().field(), "voxel_type");
    } else if (r.ok()) {
      while ((*r)->next().ok()) {
        Volume v;
        (void)(*r)->reconstruct(v);
      }
    }
  }
}

}  // namespace v4d::testing

#endif  // V4D_COMMON_TESTS_TEST_UTIL_H_
