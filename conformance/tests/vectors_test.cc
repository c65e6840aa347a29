// The checked-in vectors against what they claim: the features their bytes show, the voxels the
// hand-assembled ones were built to hold, the fields named by the reference decoder's errors.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "conformance/decoder_under_test.h"
#include "conformance/features.h"
#include "conformance/vectors.h"

namespace {

namespace fs = std::filesystem;
const fs::path kVectors = V4D_CONFORMANCE_VECTORS;

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::vector<uint8_t> read_bytes(const fs::path& path) {
  auto bytes = conformance::read_file_bytes(path);
  EXPECT_TRUE(bytes.ok()) << bytes.status().to_string();
  return bytes.ok() ? *bytes : std::vector<uint8_t>();
}

TEST(ConformanceVectors, given_checked_in_vectors_expect_manifest_features_from_their_bytes_covering_the_required_set) {
  const nlohmann::json index = read_json(kVectors / "index.json");
  std::set<std::string> covered;
  uint64_t total_bytes = 0;
  for (const auto& name : index["positive"]) {
    const nlohmann::json m = read_json(kVectors / (name.get<std::string>() + ".json"));
    const std::vector<uint8_t> bytes = read_bytes(kVectors / m["file"].get<std::string>());
    total_bytes += bytes.size();
    auto features = conformance::scan_features(bytes);
    ASSERT_TRUE(features.ok()) << name << ": " << features.status().to_string();
    EXPECT_EQ(*features, m["features"].get<std::set<std::string>>()) << name;
    covered.insert(features->begin(), features->end());
  }
  for (const std::string& f : conformance::required_features()) EXPECT_TRUE(covered.count(f)) << f;
  for (const auto& entry : fs::recursive_directory_iterator(kVectors)) {
    if (entry.is_regular_file() && entry.path().extension() != ".mvd" && entry.path().extension() != ".dllo") {
      total_bytes += entry.file_size();
    }
  }
  EXPECT_LT(total_bytes, 5u << 20) << "the vector set must stay under 5 MB";
}

TEST(ConformanceVectors, given_negative_vectors_expect_the_reference_decoder_to_name_the_manifest_field) {
  const nlohmann::json index = read_json(kVectors / "index.json");
  ASSERT_GE(index["negative"].size(), 40u);
  for (const auto& name : index["negative"]) {
    const nlohmann::json m = read_json(kVectors / "negative" / (name.get<std::string>() + ".json"));
    const auto out = conformance::decode_step(read_bytes(kVectors / "negative" / m["file"].get<std::string>()),
                                              m["step"].get<uint32_t>(), m["strict"].get<bool>());
    ASSERT_FALSE(out.status.ok()) << name;
    EXPECT_EQ(v4d::error_code_name(out.status.code()), m["expect"].get<std::string>()) << name << ": " << out.status.to_string();
    if (m.contains("field")) {
      EXPECT_NE(out.status.field().find(m["field"].get<std::string>()), std::string::npos)
          << name << ": " << out.status.to_string();
    }
    if (out.status.code() != v4d::ErrorCode::kNotFound) {
      EXPECT_GE(out.status.byte_offset(), 0) << name << ": errors in a file say where: " << out.status.to_string();
    }
  }
}

// Voxel (x, y, z) of a decoded u8 step of the 20×12×6 assembled files.
uint8_t at(const std::vector<uint8_t>& v, uint32_t x, uint32_t y, uint32_t z) { return v.at((z * 12 + y) * 20 + x); }

TEST(ConformanceVectors, given_assembled_mvd_expect_the_voxels_it_was_built_with) {
  const auto file = read_bytes(kVectors / "mvd-assembled.mvd");
  auto s0 = conformance::decode_step(file, 0, true);
  ASSERT_TRUE(s0.status.ok()) << s0.status.to_string();
  EXPECT_EQ(at(s0.voxels, 0, 0, 0), 5);       // location 0: homogeneous 5
  EXPECT_EQ(at(s0.voxels, 8, 0, 0), 3);       // location 1: the raw ramp, first voxel (0·7 + 3)
  EXPECT_EQ(at(s0.voxels, 9, 0, 0), 10);      // ... second voxel (1·7 + 3)
  EXPECT_EQ(at(s0.voxels, 19, 11, 5), 200);   // location 11, the partial corner block
  EXPECT_EQ(at(s0.voxels, 16, 0, 0), 0);      // location 2: empty
  auto s1 = conformance::decode_step(file, 1, true);
  ASSERT_TRUE(s1.status.ok());
  EXPECT_EQ(at(s1.voxels, 0, 0, 0), 3);       // location 0 now shares KeyBlock 1
  EXPECT_EQ(at(s1.voxels, 17, 9, 1), 9);      // location 5
  auto s2 = conformance::decode_step(file, 2, true), s3 = conformance::decode_step(file, 3, true);
  ASSERT_TRUE(s2.status.ok() && s3.status.ok());
  EXPECT_EQ(at(s2.voxels, 15, 11, 5), 255);   // location 10, released after step 2
  EXPECT_EQ(at(s3.voxels, 15, 11, 5), 0);
  EXPECT_EQ(at(s2.voxels, 8, 8, 0), at(s3.voxels, 8, 8, 0));
  auto s4 = conformance::decode_step(file, 4, true);
  ASSERT_TRUE(s4.status.ok());
  EXPECT_EQ(s4.voxels, std::vector<uint8_t>(s4.voxels.size(), 0));
}

TEST(ConformanceVectors, given_assembled_dllo_expect_the_voxels_it_was_built_with) {
  const auto file = read_bytes(kVectors / "dllo-assembled.dllo");
  auto s0 = conformance::decode_step(file, 0, true);
  ASSERT_TRUE(s0.status.ok()) << s0.status.to_string();
  EXPECT_EQ(at(s0.voxels, 4, 4, 0), 10);   // root 0, whole
  EXPECT_EQ(at(s0.voxels, 8, 0, 0), 20);   // root 1, depth 1
  EXPECT_EQ(at(s0.voxels, 13, 5, 5), 33);  // root 1, depth 2
  EXPECT_EQ(at(s0.voxels, 15, 7, 5), 77);  // root 1, one voxel
  EXPECT_EQ(at(s0.voxels, 14, 7, 5), 7);   // background
  EXPECT_EQ(at(s0.voxels, 16, 0, 0), 90);
  EXPECT_EQ(at(s0.voxels, 19, 7, 3), 60);
  EXPECT_EQ(at(s0.voxels, 15, 11, 5), 50);
  auto s1 = conformance::decode_step(file, 1, true), s2 = conformance::decode_step(file, 2, true);
  ASSERT_TRUE(s1.status.ok() && s2.status.ok()) << s1.status.to_string();
  EXPECT_EQ(at(s1.voxels, 4, 4, 0), 7);    // the pseudo-empty child (4..7, 4..7, 0..3)
  EXPECT_EQ(at(s1.voxels, 4, 4, 4), 10);   // its sibling kept the split leaf's value
  EXPECT_EQ(at(s1.voxels, 15, 11, 5), 51);
  EXPECT_EQ(s1.voxels, s2.voxels);         // the unchanged delta
  auto s3 = conformance::decode_step(file, 3, true), s4 = conformance::decode_step(file, 4, true);
  ASSERT_TRUE(s3.status.ok() && s4.status.ok()) << s4.status.to_string();
  EXPECT_EQ(at(s3.voxels, 1, 0, 0), 37);   // dense: (i·37) mod 256
  EXPECT_EQ(at(s4.voxels, 1, 0, 0), 7);    // root 0 emptied
  EXPECT_EQ(at(s4.voxels, 19, 11, 5), 123);
  EXPECT_EQ(at(s4.voxels, 9, 0, 0), at(s3.voxels, 9, 0, 0));
}

}  // namespace
