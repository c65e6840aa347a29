#include "v4d/raw_io.h"

#include <gtest/gtest.h>

#include <fstream>

#include "test_util.h"
#include "v4d/nifti_io.h"
#include "v4d/sequence_io.h"

namespace v4d {
namespace {

using testing::TempDir;

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(RawIo, round_trips_voxels_geometry_and_metadata_exactly) {
  for (VoxelType type : {VoxelType::kU8, VoxelType::kU16, VoxelType::kI16, VoxelType::kF32}) {
    TempDir dir;
    auto source = testing::make_test_sequence(type, Dims{5, 4, 3}, 3);
    ASSERT_TRUE(write_raw(*source, dir / "s.json").ok());
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"s.json", "s.raw"}));
    EXPECT_EQ(std::filesystem::file_size(dir / "s.raw"), 5u * 4 * 3 * 3 * voxel_size(type));
    auto back = open_raw(dir / "s.json");
    ASSERT_TRUE(back.ok()) << back.status().to_string();
    EXPECT_TRUE((*back)->info() == source->info()) << "VolumeInfo differs for " << voxel_type_name(type);
    Volume v;
    for (uint32_t t = 0; t < 3; ++t) {
      ASSERT_TRUE((*back)->read_step(t, v).ok());
      EXPECT_TRUE(v == source->step(t));
    }
  }
}

TEST(RawIo, given_nifti_through_raw_and_back_expect_same_nifti) {
  TempDir dir;
  auto source = testing::make_test_sequence(VoxelType::kI16, Dims{6, 5, 4}, 2);
  ASSERT_TRUE(write_nifti(*source, dir / "in.nii").ok());
  auto nifti = open_sequence(dir / "in.nii");
  ASSERT_TRUE(nifti.ok());
  ASSERT_TRUE(write_sequence(**nifti, dir / "mid.json").ok());
  auto raw = open_sequence(dir / "mid.json");
  ASSERT_TRUE(raw.ok());
  ASSERT_TRUE(write_sequence(**raw, dir / "out.nii").ok());
  testing::expect_same_nifti(dir / "in.nii", dir / "out.nii");
}

TEST(RawIo, given_minimal_sidecar_expect_defaults) {
  TempDir dir;
  write_text(dir / "m.json", R"({"format": "v4d-raw", "dims": [2, 2, 1], "steps": 2, "voxel_type": "u8"})");
  testing::write_bytes(dir / "m.raw", {1, 2, 3, 4, 5, 6, 7, 8});
  auto seq = open_raw(dir / "m.json");
  ASSERT_TRUE(seq.ok()) << seq.status().to_string();
  EXPECT_EQ((*seq)->step_count(), 2u);
  EXPECT_EQ((*seq)->info().spacing, (std::array<double, 3>{1, 1, 1}));
  Volume v;
  ASSERT_TRUE((*seq)->read_step(1, v).ok());
  EXPECT_EQ(v.voxels<uint8_t>()[0], 5);
}

TEST(RawIo, given_data_size_mismatch_expect_truncated_or_corrupt) {
  TempDir dir;
  write_text(dir / "m.json", R"({"format": "v4d-raw", "dims": [2, 2, 1], "steps": 2, "voxel_type": "u16"})");
  testing::write_bytes(dir / "m.raw", std::vector<uint8_t>(15));
  Result<std::unique_ptr<VolumeSequence>> short_file = open_raw(dir / "m.json");
  EXPECT_EQ(short_file.status().code(), ErrorCode::kTruncated);
  EXPECT_EQ(short_file.status().byte_offset(), 15);
  testing::write_bytes(dir / "m.raw", std::vector<uint8_t>(17));
  EXPECT_EQ(open_raw(dir / "m.json").status().code(), ErrorCode::kCorrupt);
  std::filesystem::remove(dir / "m.raw");
  EXPECT_EQ(open_raw(dir / "m.json").status().code(), ErrorCode::kNotFound);
}

TEST(RawIo, given_bad_sidecars_expect_clear_errors) {
  TempDir dir;
  testing::write_bytes(dir / "x.raw", std::vector<uint8_t>(8));
  struct Case {
    const char* json;
    ErrorCode code;
    const char* field;
  };
  const Case cases[] = {
      {"{not json", ErrorCode::kCorrupt, ""},
      {R"([1, 2])", ErrorCode::kCorrupt, ""},
      {R"({"dims": [2, 2, 2], "steps": 1, "voxel_type": "u8"})", ErrorCode::kCorrupt, "format"},
      {R"({"format": "nope", "dims": [2, 2, 2], "steps": 1, "voxel_type": "u8"})", ErrorCode::kCorrupt, "format"},
      {R"({"format": "v4d-raw", "version": 9, "dims": [2, 2, 2], "steps": 1, "voxel_type": "u8"})", ErrorCode::kUnsupported, "version"},
      {R"({"format": "v4d-raw", "dims": [2, 2], "steps": 1, "voxel_type": "u8"})", ErrorCode::kCorrupt, "dims"},
      {R"({"format": "v4d-raw", "dims": [2, 0, 2], "steps": 1, "voxel_type": "u8"})", ErrorCode::kCorrupt, "dims"},
      {R"({"format": "v4d-raw", "dims": [2, -2, 2], "steps": 1, "voxel_type": "u8"})", ErrorCode::kCorrupt, "dims"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": 0, "voxel_type": "u8"})", ErrorCode::kCorrupt, "steps"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": "1", "voxel_type": "u8"})", ErrorCode::kCorrupt, "steps"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": 1, "voxel_type": "f128"})", ErrorCode::kCorrupt, "voxel_type"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": 1, "voxel_type": "u8", "byte_order": "big"})", ErrorCode::kUnsupported, "byte_order"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": 1, "voxel_type": "i64"})", ErrorCode::kCorrupt, "voxel_type"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": 1, "voxel_type": "u8", "spacing": [1, 1]})", ErrorCode::kCorrupt, "spacing"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": 1, "voxel_type": "u8", "voxel_to_world": [[1]]})", ErrorCode::kCorrupt, "voxel_to_world"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": 1, "voxel_type": "u8", "metadata": {"a": 1}})", ErrorCode::kCorrupt, "metadata"},
      {R"({"format": "v4d-raw", "dims": [2, 2, 2], "steps": 1, "voxel_type": "u8", "time_unit": "fortnight"})", ErrorCode::kCorrupt, "time_unit"},
  };
  for (const Case& c : cases) {
    write_text(dir / "x.json", c.json);
    auto r = open_raw(dir / "x.json");
    ASSERT_FALSE(r.ok()) << c.json;
    EXPECT_EQ(r.status().code(), c.code) << c.json << ": " << r.status().to_string();
    EXPECT_EQ(r.status().field(), c.field) << c.json;
  }
  // dims of 2^32-1 on every axis overflow; the sidecar is refused before any file is read.
  write_text(dir / "x.json", R"({"format": "v4d-raw", "dims": [4294967295, 4294967295, 4294967295], "steps": 1, "voxel_type": "f32"})");
  EXPECT_EQ(open_raw(dir / "x.json").status().code(), ErrorCode::kLimitExceeded);
}

TEST(SequenceIo, picks_the_format_by_extension) {
  EXPECT_EQ(*sequence_file_format("a/b.nii.gz"), SequenceFileFormat::kNifti);
  EXPECT_EQ(*sequence_file_format("b.hdr"), SequenceFileFormat::kNifti);
  EXPECT_EQ(*sequence_file_format("b.json"), SequenceFileFormat::kRawJson);
  EXPECT_EQ(sequence_file_format("b.mvd").status().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace v4d
