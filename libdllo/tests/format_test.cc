// The DLLO byte layout's own parts (the GOV container is tested in common/).
#include "format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace dllo::format {
namespace {

using v4d::ErrorCode;
using v4d::VoxelType;

Forest make_forest(v4d::Dims dims, uint8_t root_level, uint8_t min_leaf) {
  return std::move(Forest::make(dims, root_level, min_leaf)).value();
}

OctantRecord round_trip(const OctantRecord& rec, const Forest& f, VoxelType type, uint32_t previous_root = 0) {
  v4d::ByteWriter w;
  write_octant_record(w, rec, previous_root, type);
  v4d::ByteReader r(w.data(), 1000);
  OctantRecord out;
  uint32_t root = previous_root;
  const v4d::Status st = read_octant_record(r, f, type, root, out);
  EXPECT_TRUE(st.ok()) << st.to_string();
  EXPECT_EQ(r.remaining(), 0u);
  EXPECT_EQ(root, rec.key.root);
  return out;
}

TEST(DlloFormat, given_keys_of_every_depth_expect_the_leading_one_code_round_trip) {
  // A 1024³ root: depths 0..10, every code-key length from 1 to 31 bits.
  const Forest f = make_forest({1024, 1024, 1024}, 10, 0);
  for (uint8_t d = 0; d <= 10; ++d) {
    const uint32_t last = (1u << d) - 1;
    for (auto [x, y, z] : {std::array<uint32_t, 3>{0, 0, 0}, {last, 0, last / 2}, {last, last, last}}) {
      OctantRecord rec;
      rec.key = {0, d, x, y, z};
      EXPECT_EQ(octant_code(rec.key) >> (3 * d), 1u) << "the leading 1 marks the depth";
      const OctantRecord out = round_trip(rec, f, VoxelType::kU8);
      EXPECT_EQ(out.key, rec.key) << int(d);
    }
  }
}

TEST(DlloFormat, given_homogeneous_and_voxel_records_expect_fields_round_trip) {
  const Forest f = make_forest({40, 30, 20}, 5, 3);  // 2×1×1 roots of 32³, clipped
  OctantRecord h;
  h.key = {1, 1, 0, 0, 0};
  h.kind = RecordKind::kHomogeneous;
  h.value = -1234;
  h.mean = -1233.5f;
  h.variance = 2.25f;
  const OctantRecord hh = round_trip(h, f, VoxelType::kI16);
  EXPECT_EQ(hh.kind, RecordKind::kHomogeneous);
  EXPECT_EQ(hh.value, -1234);
  EXPECT_EQ(hh.mean, -1233.5f);
  EXPECT_EQ(hh.variance, 2.25f);
  OctantRecord v;
  v.key = {1, 2, 0, 3, 2};  // the clipped corner: 8×6×4 voxels at (32, 24, 16)
  v.kind = RecordKind::kVoxels;
  v.coding = v4d::BlockCoding::kRaw;
  const std::vector<uint8_t> payload(f.box(v.key).voxel_count() * 2, 7);
  v.payload = payload;
  const OctantRecord vv = round_trip(v, f, VoxelType::kU16, 1);
  EXPECT_EQ(vv.coding, v4d::BlockCoding::kRaw);
  EXPECT_EQ(vv.payload.size(), payload.size());
  EXPECT_EQ(vv.payload_offset, 1000u + 1 + 1 + 1 + 1 + 2);  // root delta, key, kind, coding, size
}

v4d::Status parse(std::vector<uint8_t> bytes, const Forest& f, VoxelType type = VoxelType::kU16) {
  v4d::ByteReader r(bytes, 500);
  uint32_t root = 0;
  OctantRecord out;
  return read_octant_record(r, f, type, root, out);
}

TEST(DlloFormat, given_hostile_records_expect_corrupt_naming_the_field) {
  const Forest f = make_forest({40, 30, 20}, 5, 3);  // max depth 2, 2 roots
  EXPECT_EQ(parse({2, 1, 0}, f).field(), "root_delta") << "root 2 of 2";
  EXPECT_EQ(parse({0, 0, 0}, f).field(), "octant_key") << "code 0 has no leading 1";
  EXPECT_EQ(parse({0, 0x80, 0x04, 0}, f).field(), "octant_key") << "depth 3 below the tree";
  EXPECT_EQ(parse({0, 0x03, 0}, f).field(), "octant_key") << "code 3 = 1|1: not a whole number of digits";
  EXPECT_TRUE(parse({0, 0x0F, 0}, f).ok()) << "code 15 = 1|111: depth 1, node (1, 1, 1)";
  // Root 1 is clipped to 8 voxels in x: its node (depth 1, x = 1) lies outside the volume.
  EXPECT_EQ(parse({1, 0x09, 0}, f).field(), "octant_key");
  EXPECT_EQ(parse({0, 1, 3}, f).field(), "octant_kind");
  EXPECT_EQ(parse({0, 1, 1, 0x00, 0x00, 0x00, 0x00, 0, 0, 0, 0}, f, VoxelType::kF32).code(), ErrorCode::kTruncated);
  // A voxel octant above the minimum size; a payload that cannot hold the box; a bad coding.
  EXPECT_EQ(parse({0, 1, 2, 0, 1, 0}, f).field(), "octant_key");
  EXPECT_EQ(parse({0, 0x40, 2, 0, 1, 0}, f).field(), "payload_size");
  EXPECT_EQ(parse({0, 0x40, 2, 9, 1, 0}, f).field(), "coding");
  EXPECT_EQ(parse({0, 0x40, 2, 0, 0x80, 0x80, 0x01}, f).field(), "payload_size") << "past the record";
  // A homogeneous value: any u8 is one, and any f32 bit pattern (lossless files keep NaN).
  EXPECT_TRUE(parse({0, 1, 1, 0xFF, 0, 0, 0, 0, 0, 0, 0, 0}, f, VoxelType::kU8).ok());
  v4d::ByteWriter w;
  w.varint(0);
  w.varint(1);
  w.u8(1);
  w.f32(std::numeric_limits<float>::infinity());
  w.f32(0);
  w.f32(0);
  EXPECT_TRUE(parse(w.take(), f, VoxelType::kF32).ok());
}

TEST(DlloFormat, given_header_expect_round_trip_and_bad_fields_rejected) {
  FileHeader h;
  h.info.dims = {256, 256, 12};
  h.info.type = VoxelType::kU16;
  h.info.metadata["nifti.descrip"] = "phantom";
  h.step_count = 39;
  h.error_mode = ErrorMode::kMaxAbs;
  h.root_level = 8;
  h.min_leaf_level = 3;
  h.gov_length = 8;
  h.background = 0;
  h.error_bound = 40;
  h.variance_threshold = std::numeric_limits<double>::infinity();
  auto bytes = write_file_header(h);
  auto size = parse_header_size(bytes);
  ASSERT_TRUE(size.ok());
  EXPECT_EQ(*size, bytes.size());
  auto back = parse_file_header(bytes);
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  EXPECT_TRUE(back->info == h.info);
  EXPECT_EQ(back->root_level, 8);
  EXPECT_EQ(back->gov_length, 8u);
  EXPECT_TRUE(std::isinf(back->variance_threshold));
  auto damaged = bytes;
  damaged[35] = 9;  // min leaf level above the root level; the CRC catches it first
  EXPECT_EQ(parse_file_header(damaged).status().code(), ErrorCode::kChecksumMismatch);
}

TEST(DlloFormat, given_step_record_header_expect_kinds_and_counts_checked) {
  StepRecordHeader s;
  s.step = 5;
  s.kind = StepKind::kDelta;
  s.record_count = 2;
  const std::vector<uint8_t> body(10, 1);
  auto head = write_step_record_header(s, body);
  ASSERT_EQ(head.size(), kStepRecordHeaderSize);
  auto back = parse_step_record_header(head, 77);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->body_size, 10u);
  EXPECT_EQ(back->crc, step_record_crc(head, body));
  auto kind = head;
  kind[4] = 3;
  EXPECT_EQ(parse_step_record_header(kind, 77).status().field(), "step_kind");
  auto count = head;
  count[8] = 4;  // 4 records cannot fit 10 bytes
  EXPECT_EQ(parse_step_record_header(count, 77).status().field(), "record_count");
  auto reserved = head;
  reserved[6] = 1;
  EXPECT_EQ(parse_step_record_header(reserved, 77).status().field(), "reserved");
}

}  // namespace
}  // namespace dllo::format
