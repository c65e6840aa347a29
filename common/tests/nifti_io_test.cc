#include "v4d/nifti_io.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <random>

#include "test_util.h"
#include "v4d/sequence_io.h"

namespace v4d {
namespace {

using testing::TempDir;

void expect_same_steps(VolumeSequence& a, VolumeSequence& b) {
  ASSERT_EQ(a.step_count(), b.step_count());
  Volume va, vb;
  for (uint32_t t = 0; t < a.step_count(); ++t) {
    ASSERT_TRUE(a.read_step(t, va).ok());
    Status s = b.read_step(t, vb);
    ASSERT_TRUE(s.ok()) << s.to_string();
    EXPECT_TRUE(va == vb) << "step " << t << " differs";
  }
}

void expect_same_geometry(const VolumeInfo& a, const VolumeInfo& b, double affine_tolerance) {
  EXPECT_EQ(a.dims, b.dims);
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.spacing, b.spacing);
  EXPECT_EQ(a.spatial_unit, b.spatial_unit);
  EXPECT_EQ(a.time_step, b.time_step);
  EXPECT_EQ(a.time_unit, b.time_unit);
  EXPECT_EQ(a.scale_slope, b.scale_slope);
  EXPECT_EQ(a.scale_intercept, b.scale_intercept);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      EXPECT_NEAR(a.voxel_to_world[r][c], b.voxel_to_world[r][c], affine_tolerance) << r << c;
    }
  }
  for (const auto& [key, value] : a.metadata) {
    if (key.starts_with("nifti.")) continue;
    ASSERT_TRUE(b.metadata.contains(key)) << key;
    EXPECT_EQ(b.metadata.at(key), value) << key;
  }
}

struct RoundTripCase {
  VoxelType type;
  const char* file;
  int version;
};

class NiftiRoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(NiftiRoundTrip, given_sequence_expect_voxels_bit_exact_and_geometry_kept) {
  const RoundTripCase& c = GetParam();
  TempDir dir;
  auto source = testing::make_test_sequence(c.type, Dims{7, 5, 3}, 4);
  NiftiWriteOptions options;
  options.version = c.version;
  ASSERT_TRUE(write_nifti(*source, dir / c.file, options).ok());
  EXPECT_EQ(dir.entries(), std::vector<std::string>{c.file});  // no temporary left behind
  auto back = open_nifti(dir / c.file);
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  // NIfTI-1 stores the affine in float32; NIfTI-2 in float64.
  expect_same_geometry(source->info(), (*back)->info(), c.version == 1 ? 1e-5 : 0.0);
  EXPECT_EQ((*back)->info().metadata.at("nifti.version"), std::to_string(c.version));
  expect_same_steps(*source, **back);

  // Written again from what was read, the file is the same file.
  const std::string again = std::string("again-") + c.file;
  ASSERT_TRUE(write_nifti(**back, dir / again).ok());
  testing::expect_same_nifti(dir / c.file, dir / again);
}

INSTANTIATE_TEST_SUITE_P(
    AllTypesAndContainers, NiftiRoundTrip,
    ::testing::Values(RoundTripCase{VoxelType::kU8, "a.nii", 1},
                      RoundTripCase{VoxelType::kU16, "b.nii.gz", 1},
                      RoundTripCase{VoxelType::kI16, "c.nii", 2},
                      RoundTripCase{VoxelType::kF32, "d.nii.gz", 2},
                      RoundTripCase{VoxelType::kF32, "e.nii", 1}));

TEST(NiftiRead, given_steps_in_any_order_expect_the_same_volumes) {
  TempDir dir;
  auto source = testing::make_test_sequence(VoxelType::kI16, Dims{6, 6, 6}, 5);
  ASSERT_TRUE(write_nifti(*source, dir / "s.nii.gz").ok());
  auto seq = open_nifti(dir / "s.nii.gz");
  ASSERT_TRUE(seq.ok());
  Volume v;
  for (uint32_t t : {3u, 0u, 4u, 4u, 1u, 2u}) {
    ASSERT_TRUE((*seq)->read_step(t, v).ok());
    EXPECT_TRUE(v == source->step(t)) << "step " << t;
  }
  EXPECT_EQ((*seq)->read_step(5, v).code(), ErrorCode::kNotFound);
}

TEST(NiftiRead, given_single_volume_expect_one_step_and_3d_header_kept) {
  TempDir dir;
  auto source = testing::make_test_sequence(VoxelType::kU8, Dims{4, 4, 4}, 1);
  ASSERT_TRUE(write_nifti(*source, dir / "one.nii").ok());
  auto seq = open_nifti(dir / "one.nii");
  ASSERT_TRUE(seq.ok());
  EXPECT_EQ((*seq)->step_count(), 1u);
  EXPECT_EQ((*seq)->info().metadata.at("nifti.ndim"), "3");
}

// --- hostile headers --------------------------------------------------------------------------

// A valid small NIfTI-1 (or -2) file to damage. NIfTI-1 offsets: dim int16[8] at 40,
// datatype at 70, bitpix at 72. NIfTI-2: datatype at 12, bitpix at 14, dim int64[8] at 16.
std::vector<uint8_t> valid_file(const TempDir& dir, int version, VoxelType type = VoxelType::kU16) {
  auto source = testing::make_test_sequence(type, Dims{4, 3, 2}, 2);
  NiftiWriteOptions options;
  options.version = version;
  EXPECT_TRUE(write_nifti(*source, dir / "valid.nii", options).ok());
  return testing::read_bytes(dir / "valid.nii");
}

template <class T>
void poke(std::vector<uint8_t>& bytes, size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

Status open_bytes(const TempDir& dir, const std::vector<uint8_t>& bytes, const char* name = "bad.nii") {
  testing::write_bytes(dir / name, bytes);
  auto seq = open_nifti(dir / name);
  if (!seq.ok()) return seq.status();
  Volume v;
  for (uint32_t t = 0; t < (*seq)->step_count(); ++t) V4D_RETURN_IF_ERROR((*seq)->read_step(t, v));
  return ok_status();
}

TEST(NiftiHostile, given_zero_or_negative_dim_expect_corrupt_naming_the_field) {
  TempDir dir;
  auto bytes = valid_file(dir, 1);
  poke<int16_t>(bytes, 42, 0);
  Status s = open_bytes(dir, bytes);
  EXPECT_EQ(s.code(), ErrorCode::kCorrupt);
  EXPECT_EQ(s.field(), "dim[1]");
  EXPECT_EQ(s.byte_offset(), 42);

  bytes = valid_file(dir, 1);
  poke<int16_t>(bytes, 44, -3);
  s = open_bytes(dir, bytes);
  EXPECT_EQ(s.code(), ErrorCode::kCorrupt);
  EXPECT_EQ(s.field(), "dim[2]");
  EXPECT_NE(s.message().find("-3"), std::string::npos);

  bytes = valid_file(dir, 1);
  poke<int16_t>(bytes, 40, 0);
  EXPECT_EQ(open_bytes(dir, bytes).field(), "dim[0]");
}

TEST(NiftiHostile, given_unsupported_datatype_expect_unsupported_naming_it) {
  struct Case {
    int16_t datatype, bitpix;
    const char* name;
  };
  for (const Case& c : {Case{256, 8, "INT8"}, Case{128, 24, "RGB24"}, Case{1024, 64, "INT64"},
                        Case{32, 64, "COMPLEX64"}, Case{2304, 32, "RGBA32"}}) {
    TempDir dir;
    auto bytes = valid_file(dir, 1);
    poke<int16_t>(bytes, 70, c.datatype);
    poke<int16_t>(bytes, 72, c.bitpix);
    Status s = open_bytes(dir, bytes);
    EXPECT_EQ(s.code(), ErrorCode::kUnsupported) << c.name;
    EXPECT_NE(s.message().find(c.name), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("FLOAT64"), std::string::npos) << "the message lists what v4d reads: " << s.message();
    EXPECT_EQ(s.field(), "datatype");
  }
}

TEST(NiftiHostile, given_5d_data_expect_unsupported) {
  TempDir dir;
  auto bytes = valid_file(dir, 1);
  poke<int16_t>(bytes, 40, 5);
  poke<int16_t>(bytes, 50, 3);  // dim[5]
  EXPECT_EQ(open_bytes(dir, bytes).code(), ErrorCode::kUnsupported);
}

TEST(NiftiHostile, given_dims_beyond_memory_or_overflowing_expect_limit_exceeded) {
  TempDir dir;
  auto bytes = valid_file(dir, 1);
  for (int i = 1; i <= 4; ++i) poke<int16_t>(bytes, 40 + 2 * i, 32767);  // 70 TB per volume
  EXPECT_EQ(open_bytes(dir, bytes).code(), ErrorCode::kLimitExceeded);

  bytes = valid_file(dir, 2);
  for (int i = 1; i <= 3; ++i) poke<int64_t>(bytes, 16 + 8 * i, int64_t{1} << 40);  // 2^120 voxels
  EXPECT_EQ(open_bytes(dir, bytes).code(), ErrorCode::kLimitExceeded);

  bytes = valid_file(dir, 2);
  poke<int64_t>(bytes, 16 + 8 * 1, int64_t{1} << 31);
  poke<int64_t>(bytes, 16 + 8 * 2, int64_t{1} << 31);
  poke<int64_t>(bytes, 16 + 8 * 3, int64_t{1} << 31);  // 2^93 voxels: overflows 64 bits
  EXPECT_EQ(open_bytes(dir, bytes).code(), ErrorCode::kLimitExceeded);
}

TEST(NiftiHostile, given_volume_above_configured_limit_expect_limit_exceeded) {
  TempDir dir;
  valid_file(dir, 1);
  ReadOptions tight;
  tight.max_volume_bytes = 10;  // one volume is 4·3·2·2 = 48 bytes
  EXPECT_EQ(open_nifti(dir / "valid.nii", tight).status().code(), ErrorCode::kLimitExceeded);
}

TEST(NiftiHostile, given_truncated_file_expect_truncated_at_every_cut) {
  TempDir dir;
  const auto bytes = valid_file(dir, 1);
  for (size_t cut : {size_t{0}, size_t{100}, size_t{347}, bytes.size() - 48, bytes.size() - 1}) {
    std::vector<uint8_t> partial(bytes.begin(), bytes.begin() + static_cast<ptrdiff_t>(cut));
    Status s = open_bytes(dir, partial);
    EXPECT_EQ(s.code(), ErrorCode::kTruncated) << "cut at " << cut << ": " << s.to_string();
  }
}

TEST(NiftiHostile, given_truncated_gzip_expect_truncated_when_reading) {
  TempDir dir;
  auto source = testing::make_test_sequence(VoxelType::kU16, Dims{32, 32, 8}, 3);
  ASSERT_TRUE(write_nifti(*source, dir / "full.nii.gz").ok());
  auto bytes = testing::read_bytes(dir / "full.nii.gz");
  bytes.resize(bytes.size() * 2 / 3);
  Status s = open_bytes(dir, bytes, "cut.nii.gz");
  EXPECT_EQ(s.code(), ErrorCode::kTruncated) << s.to_string();
}

TEST(NiftiHostile, given_not_nifti_expect_corrupt) {
  TempDir dir;
  EXPECT_EQ(open_bytes(dir, std::vector<uint8_t>(1000, 0x41)).code(), ErrorCode::kCorrupt);
  EXPECT_EQ(open_nifti(dir / "absent.nii").status().code(), ErrorCode::kNotFound);
}

TEST(NiftiNonFinite, given_nan_expect_rejected_by_default_and_bit_exact_when_allowed) {
  TempDir dir;
  VolumeInfo info;
  info.dims = {3, 3, 1};
  info.type = VoxelType::kF32;
  std::vector<Volume> steps(2, Volume(info.dims, VoxelType::kF32));
  const uint32_t payload_nan = 0x7fc01234;
  steps[1].voxels<float>()[4] = std::bit_cast<float>(payload_nan);
  steps[1].voxels<float>()[5] = -INFINITY;
  auto seq = InMemorySequence::create(info, steps);
  ASSERT_TRUE(seq.ok());
  ASSERT_TRUE(write_nifti(**seq, dir / "nan.nii").ok());

  auto strict = open_nifti(dir / "nan.nii");
  ASSERT_TRUE(strict.ok());
  Volume v;
  EXPECT_TRUE((*strict)->read_step(0, v).ok());
  Status s = (*strict)->read_step(1, v);
  EXPECT_EQ(s.code(), ErrorCode::kUnsupported);
  EXPECT_NE(s.message().find("NaN voxel at (1, 1, 0) of step 1"), std::string::npos) << s.message();

  ReadOptions allow;
  allow.allow_non_finite = true;
  auto lenient = open_nifti(dir / "nan.nii", allow);
  ASSERT_TRUE(lenient.ok());
  ASSERT_TRUE((*lenient)->read_step(1, v).ok());
  EXPECT_EQ(std::bit_cast<uint32_t>(v.voxels<float>()[4]), payload_nan);
  EXPECT_EQ(v.voxels<float>()[5], -INFINITY);
}

// --- header fields libnifti drops -------------------------------------------------------------

// Where the fields live. NIfTI-1: pixdim[0] at 76 (float), descrip at 148 (80 bytes), aux_file at
// 228 (24), qform_code at 252 (int16), quatern_b..qoffset_z at 256 (6 floats), intent_name at
// 328 (16), data_type at 4 (10), db_name at 14 (18). NIfTI-2: pixdim[0] at 104 (double), descrip
// at 240, aux_file at 320, qform_code at 344 (int32), quatern_b..qoffset_z at 352 (6 doubles),
// intent_name at 508.
struct HeaderLayout {
  int version;
  size_t header_size, pixdim0, descrip, aux_file, qform_code, quatern_b, intent_name;
};
constexpr HeaderLayout kNifti1Layout{1, 348, 76, 148, 228, 252, 256, 328};
constexpr HeaderLayout kNifti2Layout{2, 540, 104, 240, 320, 344, 352, 508};
void PrintTo(const HeaderLayout& l, std::ostream* os) { *os << "NIfTI-" << l.version; }

template <class Real>
void poke_qform(std::vector<uint8_t>& bytes, const HeaderLayout& l) {
  const Real params[6] = {Real(0.125), Real(-0.25), Real(0.5), Real(11.5), Real(-7.25), Real(3.75)};
  std::memcpy(bytes.data() + l.quatern_b, params, sizeof(params));
  const Real qfac = -1;
  std::memcpy(bytes.data() + l.pixdim0, &qfac, sizeof(qfac));
}

// The file written back from what v4d read of `bytes`, and whether its header is byte for byte
// the header of `bytes` (the extensions after it too: v4d keeps those verbatim).
void expect_header_bytes_kept(const TempDir& dir, const std::vector<uint8_t>& bytes,
                              const HeaderLayout& l, const std::string& name) {
  testing::write_bytes(dir / (name + ".nii"), bytes);
  auto seq = open_nifti(dir / (name + ".nii"));
  ASSERT_TRUE(seq.ok()) << seq.status().to_string();
  Status written = write_nifti(**seq, dir / (name + "-copy.nii"));
  ASSERT_TRUE(written.ok()) << written.to_string();
  const auto copy = testing::read_bytes(dir / (name + "-copy.nii"));
  ASSERT_EQ(copy.size(), bytes.size());
  for (size_t i = 0; i < l.header_size; ++i) {
    EXPECT_EQ(int{copy[i]}, int{bytes[i]}) << "NIfTI-" << l.version << " header byte " << i;
  }
  EXPECT_TRUE(copy == bytes) << "the extensions or voxels differ";
}

class NiftiStoredFields : public ::testing::TestWithParam<HeaderLayout> {};

TEST_P(NiftiStoredFields, given_qform_parameters_with_qform_code_0_expect_them_kept) {
  const HeaderLayout& l = GetParam();
  TempDir dir;
  auto bytes = valid_file(dir, l.version);
  if (l.version == 2) {
    poke<int32_t>(bytes, l.qform_code, 0);
    poke_qform<double>(bytes, l);
  } else {
    poke<int16_t>(bytes, l.qform_code, 0);
    poke_qform<float>(bytes, l);
  }
  expect_header_bytes_kept(dir, bytes, l, "qform0");
  auto seq = open_nifti(dir / "qform0.nii");
  ASSERT_TRUE(seq.ok());
  const auto& md = (*seq)->info().metadata;
  EXPECT_EQ(md.at("nifti.qform_code"), "0");
  EXPECT_EQ(md.at("nifti.quatern_b"), "0.125");
  EXPECT_EQ(md.at("nifti.qoffset_y"), "-7.25");
  EXPECT_EQ(md.at("nifti.qfac"), "-1");
}

TEST_P(NiftiStoredFields, given_fixed_strings_with_bytes_after_nul_expect_them_kept_byte_for_byte) {
  const HeaderLayout& l = GetParam();
  TempDir dir;
  auto bytes = valid_file(dir, l.version);
  // descrip: text, a NUL, then more text (what some scanners leave behind); aux_file: all 24
  // bytes used, no NUL; intent_name: a non-printable byte.
  const char descrip[80] = "FSL4.0\0stale bytes after the NUL";
  std::memcpy(bytes.data() + l.descrip, descrip, sizeof(descrip));
  std::memcpy(bytes.data() + l.aux_file, "abcdefghijklmnopqrstuvwx", 24);
  std::memcpy(bytes.data() + l.intent_name, "t\x01map\0\0\0\0\0\0\0\0\0\0\xff", 16);
  if (l.version == 1) {
    std::memcpy(bytes.data() + 4, "dsr\0\0\0\0\0\0x", 10);  // data_type, unused since NIfTI-1
    std::memcpy(bytes.data() + 14, "db name", 7);              // db_name
  }
  expect_header_bytes_kept(dir, bytes, l, "strings");
  auto seq = open_nifti(dir / "strings.nii");
  ASSERT_TRUE(seq.ok());
  const auto& md = (*seq)->info().metadata;
  EXPECT_FALSE(md.contains("nifti.descrip"));
  EXPECT_EQ(md.at("nifti.descrip.hex").substr(0, 14), "46534c342e3000");  // "FSL4.0\0"
  EXPECT_EQ(md.at("nifti.aux_file"), "abcdefghijklmnopqrstuvwx");
  EXPECT_EQ(md.at("nifti.intent_name.hex"), "74016d617000000000000000000000ff");
  if (l.version == 1) {
    EXPECT_EQ(md.at("nifti.db_name"), "db name");
  }
}

INSTANTIATE_TEST_SUITE_P(BothVersions, NiftiStoredFields,
                         ::testing::Values(kNifti1Layout, kNifti2Layout),
                         [](const auto& param_info) {
                           return "nifti" + std::to_string(param_info.param.version);
                         });

TEST(NiftiFixedStrings, given_plain_descrip_expect_text_metadata_that_writes_back) {
  TempDir dir;
  VolumeInfo info = testing::make_test_sequence(VoxelType::kU8, Dims{2, 2, 2}, 1)->info();
  info.metadata["nifti.descrip"] = "written by a unit test";
  std::vector<Volume> steps;
  steps.emplace_back(info.dims, info.type);
  auto source = InMemorySequence::create(info, std::move(steps));
  ASSERT_TRUE(source.ok());
  ASSERT_TRUE(write_nifti(**source, dir / "d.nii").ok());
  auto back = open_nifti(dir / "d.nii");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ((*back)->info().metadata.at("nifti.descrip"), "written by a unit test");
  EXPECT_FALSE((*back)->info().metadata.contains("nifti.descrip.hex"));
}

// A source that fails part way, to check that a failed write leaves nothing behind.
class FailingSequence final : public VolumeSequence {
 public:
  explicit FailingSequence(std::unique_ptr<InMemorySequence> inner) : inner_(std::move(inner)) {}
  const VolumeInfo& info() const override { return inner_->info(); }
  uint32_t step_count() const override { return inner_->step_count(); }
  Status read_step(uint32_t t, Volume& out) override {
    if (t == 1) return Status(ErrorCode::kIoError, "source failed");
    return inner_->read_step(t, out);
  }

 private:
  std::unique_ptr<InMemorySequence> inner_;
};

TEST(NiftiWrite, given_source_failing_midway_expect_error_and_no_file) {
  TempDir dir;
  FailingSequence failing(testing::make_test_sequence(VoxelType::kU16, Dims{8, 8, 8}, 3));
  EXPECT_EQ(write_nifti(failing, dir / "out.nii.gz").code(), ErrorCode::kIoError);
  EXPECT_EQ(write_sequence(failing, dir / "out.json").code(), ErrorCode::kIoError);
  EXPECT_TRUE(dir.entries().empty());
}

// A write that the system refuses (here: beyond RLIMIT_FSIZE, in a child process so that the
// limit does not reach the test runner) reports the system's reason and names the output.
TEST(NiftiWrite, given_gzip_output_the_system_refuses_expect_the_reason_in_the_error) {
  TempDir dir;
  const auto out = dir / "big.nii.gz";
  // Pseudo-random voxels, so that the gzip stream stays well above the 64 KiB limit.
  const VolumeInfo info = testing::make_test_sequence(VoxelType::kU16, Dims{64, 64, 16}, 1)->info();
  std::mt19937 random(7);
  std::vector<Volume> steps;
  for (int t = 0; t < 2; ++t) {
    Volume& v = steps.emplace_back(info.dims, info.type);
    for (uint8_t& b : v.bytes()) b = static_cast<uint8_t>(random());
  }
  auto source = InMemorySequence::create(info, std::move(steps));
  ASSERT_TRUE(source.ok());
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipe_fds[0]);
    signal(SIGXFSZ, SIG_IGN);  // write(2) then fails with EFBIG instead of killing the process
    const rlimit limit{64 << 10, 64 << 10};
    setrlimit(RLIMIT_FSIZE, &limit);
    const std::string message = write_nifti(**source, out).to_string();
    (void)!write(pipe_fds[1], message.data(), message.size());
    _exit(0);
  }
  close(pipe_fds[1]);
  std::string message;
  char buffer[512];
  for (ssize_t n; (n = read(pipe_fds[0], buffer, sizeof(buffer))) > 0;) message.append(buffer, n);
  close(pipe_fds[0]);
  int wstatus = 0;
  ASSERT_EQ(waitpid(child, &wstatus, 0), child);
  ASSERT_TRUE(WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0) << wstatus;
  EXPECT_NE(message.find(std::strerror(EFBIG)), std::string::npos) << message;
  EXPECT_NE(message.find(out.string()), std::string::npos) << message;
  EXPECT_TRUE(dir.entries().empty()) << "a partial file was left behind";
}

TEST(NiftiWrite, given_wrong_extension_or_version_expect_invalid_argument) {
  TempDir dir;
  auto source = testing::make_test_sequence(VoxelType::kU8, Dims{2, 2, 2}, 1);
  EXPECT_EQ(write_nifti(*source, dir / "x.img").code(), ErrorCode::kInvalidArgument);
  NiftiWriteOptions v3;
  v3.version = 3;
  EXPECT_EQ(write_nifti(*source, dir / "x.nii", v3).code(), ErrorCode::kInvalidArgument);
}

TEST(NiftiWrite, given_dims_beyond_nifti1_expect_nifti2) {
  TempDir dir;
  VolumeInfo info;
  info.dims = {40000, 1, 1};
  info.type = VoxelType::kU8;
  std::vector<Volume> steps;
  steps.emplace_back(info.dims, info.type);
  auto seq = InMemorySequence::create(info, std::move(steps));
  ASSERT_TRUE(seq.ok());
  ASSERT_TRUE(write_nifti(**seq, dir / "wide.nii").ok());
  auto back = open_nifti(dir / "wide.nii");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ((*back)->info().metadata.at("nifti.version"), "2");
  EXPECT_EQ((*back)->info().dims.x, 40000u);
}

}  // namespace
}  // namespace v4d
