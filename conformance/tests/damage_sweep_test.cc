// The damage sweep (issue: every positive vector truncated at every byte and with every byte
// flipped, or a dense sample of the offsets for the larger files): the reference decoder never
// crashes, hangs or returns wrong voxels without an error, and every GOV the damage did not touch
// still decodes bit-exactly.
#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <stdexcept>

#include "conformance/decoder_under_test.h"
#include "conformance/sha256.h"
#include "dllo/reader.h"
#include "mvd/reader.h"
#include "v4d/byte_source.h"

namespace {

namespace fs = std::filesystem;
const fs::path kVectors = V4D_CONFORMANCE_VECTORS;

struct Span {
  uint64_t begin, end;
  uint32_t first_step, steps;
};

struct Vector {
  std::string name;
  std::vector<uint8_t> bytes;
  std::vector<std::string> digests;  // per step
  uint64_t header_size = 0;
  std::vector<Span> govs;
  bool is_mvd = false;
};

template <class Reader>
void read_layout(Vector& v) {
  auto reader = Reader::open(v4d::make_memory_source(v.bytes));
  ASSERT_TRUE(reader.ok()) << v.name;
  v.header_size = (*reader)->info().header_size;
  for (const auto& g : (*reader)->info().govs) v.govs.push_back({g.offset, g.offset + g.size, g.first_step, g.step_count});
}

std::vector<Vector> load_vectors() {
  std::ifstream index_file(kVectors / "index.json");
  const nlohmann::json index = nlohmann::json::parse(index_file);
  std::vector<Vector> out;
  for (const auto& name : index["positive"]) {
    std::ifstream mf(kVectors / (name.get<std::string>() + ".json"));
    const nlohmann::json m = nlohmann::json::parse(mf);
    Vector v;
    v.name = name;
    v.bytes = *conformance::read_file_bytes(kVectors / m["file"].get<std::string>());
    for (const auto& s : m["steps"]) v.digests.push_back(s["sha256"]);
    v.is_mvd = m["format"] == "mvd";
    if (v.is_mvd) {
      read_layout<mvd::Reader>(v);
    } else {
      read_layout<dllo::Reader>(v);
    }
    out.push_back(std::move(v));
  }
  return out;
}

// Every offset of a small file; for a larger one every offset near the section boundaries (where
// parsers switch) and an even stride through the rest, about `budget` in all.
std::vector<uint64_t> offsets(const Vector& v, uint64_t budget) {
  const uint64_t n = v.bytes.size();
  std::vector<uint64_t> out;
  if (n <= budget) {
    for (uint64_t o = 0; o < n; ++o) out.push_back(o);
    return out;
  }
  std::vector<uint64_t> marks = {0, v.header_size, n - 24, n};
  for (const Span& g : v.govs) marks.insert(marks.end(), {g.begin, g.begin + 48, g.end});
  for (uint64_t m : marks) {
    for (uint64_t o = m > 24 ? m - 24 : 0; o < std::min(n, m + 24); ++o) out.push_back(o);
  }
  const uint64_t left = budget > out.size() ? budget - out.size() : 1;
  const uint64_t stride = std::max<uint64_t>(1, n / left);
  for (uint64_t o = 0; o < n; o += stride) out.push_back(o);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Each step of the damaged file as the reference decoder gives it, GOV by GOV (one open, one
// seek per GOV of the intact file), or an error.
template <class Reader, class Options>
std::vector<v4d::Result<std::string>> decode_all(const Vector& v, const std::vector<uint8_t>& damaged) {
  std::vector<v4d::Result<std::string>> out(v.digests.size(), v4d::Status(v4d::ErrorCode::kNotFound, "not decoded"));
  Options options;
  options.max_volume_bytes = 1u << 30;
  auto reader = Reader::open(v4d::make_memory_source(damaged), options);
  if (!reader.ok()) {
    std::fill(out.begin(), out.end(), reader.status());
    return out;
  }
  v4d::Volume volume;
  for (const Span& g : v.govs) {
    v4d::Status s = (*reader)->seek(g.first_step);
    for (uint32_t t = g.first_step; t < g.first_step + g.steps && s.ok(); ++t) {
      auto frame = (*reader)->next();
      s = frame.ok() ? (*reader)->reconstruct(volume) : frame.status();
      if (s.ok() && (*frame)->step != t) s = v4d::Status(v4d::ErrorCode::kInternal, "next() returned another step");
      if (s.ok()) out[t] = conformance::sha256_hex(volume.bytes());
    }
    for (uint32_t t = g.first_step; t < g.first_step + g.steps; ++t) {
      if (!s.ok() && !out[t].ok()) out[t] = s;
    }
  }
  return out;
}

// Decodes every step of the damaged file; `intact(g)` says whether GOV g was left untouched.
template <class Intact>
void expect_survives(const Vector& v, const std::vector<uint8_t>& damaged, Intact intact, const std::string& what) {
  const auto decoded = v.is_mvd ? decode_all<mvd::Reader, mvd::ReaderOptions>(v, damaged)
                                : decode_all<dllo::Reader, dllo::ReaderOptions>(v, damaged);
  for (const Span& g : v.govs) {
    const bool must_decode = intact(g);
    for (uint32_t t = g.first_step; t < g.first_step + g.steps; ++t) {
      if (decoded[t].ok()) {
        ASSERT_EQ(*decoded[t], v.digests[t]) << v.name << " " << what << ": step " << t
                                             << " decoded to wrong voxels without an error";
      } else {
        ASSERT_FALSE(must_decode) << v.name << " " << what << ": step " << t << " of an untouched GOV failed: "
                                  << decoded[t].status().to_string();
      }
    }
  }
}

// The sweep's cost is decoding every GOV once per damaged copy: all offsets of the small files,
// about 400 of each larger one keep the whole sweep near a minute under the sanitizers.
constexpr uint64_t kOffsetBudget = 400;

std::vector<std::string> vector_names() {
  std::ifstream index_file(kVectors / "index.json");
  return nlohmann::json::parse(index_file)["positive"].get<std::vector<std::string>>();
}

const Vector& vector_named(const std::string& name) {
  static const std::vector<Vector> all = load_vectors();
  for (const Vector& v : all) {
    if (v.name == name) return v;
  }
  throw std::runtime_error("no vector " + name);
}

class DamageSweep : public ::testing::TestWithParam<std::string> {};

TEST_P(DamageSweep, given_vector_truncated_at_each_offset_expect_every_complete_gov_bit_exact) {
  const Vector& v = vector_named(GetParam());
  for (uint64_t cut : offsets(v, kOffsetBudget)) {
    const std::vector<uint8_t> damaged(v.bytes.begin(), v.bytes.begin() + static_cast<long>(cut));
    expect_survives(v, damaged, [&](const Span& g) { return cut >= v.header_size && g.end <= cut; },
                    "cut at " + std::to_string(cut));
  }
}

TEST_P(DamageSweep, given_vector_with_a_byte_flipped_expect_the_other_govs_bit_exact) {
  const Vector& v = vector_named(GetParam());
  for (uint64_t at : offsets(v, kOffsetBudget)) {
    std::vector<uint8_t> damaged = v.bytes;
    damaged[at] ^= 0xA5;
    expect_survives(v, damaged, [&](const Span& g) { return at >= v.header_size && (at < g.begin || at >= g.end); },
                    "byte " + std::to_string(at) + " flipped");
  }
}

INSTANTIATE_TEST_SUITE_P(Vectors, DamageSweep, ::testing::ValuesIn(vector_names()),
                         [](const ::testing::TestParamInfo<std::string>& param) {
                           std::string name = param.param;
                           for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return name;
                         });

}  // namespace
