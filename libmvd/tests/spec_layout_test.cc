// Walks an MVD file with nothing but the offsets and sizes spec/mvd.md gives (and zlib), never
// libmvd's parsers: if the spec and the bytes disagree, this test fails.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>

#include "mvd/encoder.h"
#include "v4d/phantom.h"

namespace {

template <class T>
T at(const std::vector<uint8_t>& f, uint64_t offset) {
  T v;
  std::memcpy(&v, f.data() + offset, sizeof(T));  // little-endian host, as the spec's byte order
  return v;
}

uint32_t crc(const std::vector<uint8_t>& f, uint64_t offset, uint64_t n) {
  return static_cast<uint32_t>(::crc32(0, f.data() + offset, static_cast<uInt>(n)));
}

TEST(MvdSpecLayout, given_encoded_file_expect_every_offset_and_size_where_the_spec_puts_it) {
  v4d::PhantomOptions p;
  p.kind = v4d::PhantomKind::kHeart;
  p.dims = {30, 20, 10};
  p.steps = 5;
  p.period_steps = 2;
  auto seq = v4d::make_phantom(p);
  mvd::EncoderOptions o;
  o.mode = mvd::ErrorMode::kMaxAbs;
  o.error_bound = 6;
  o.block = {8, 8, 4};
  o.gov_length = 2;
  auto file = mvd::encode_to_memory(**seq, o);
  ASSERT_TRUE(file.ok());
  const std::vector<uint8_t>& f = *file;

  // FileHeader.
  const uint8_t magic[8] = {0x89, 'M', 'V', 'D', '\r', '\n', 0x1A, '\n'};
  ASSERT_EQ(std::memcmp(f.data(), magic, 8), 0);
  EXPECT_EQ(at<uint16_t>(f, 8), 1);
  const uint32_t header_size = at<uint32_t>(f, 12);
  EXPECT_EQ(at<uint32_t>(f, 16), 30u);
  EXPECT_EQ(at<uint32_t>(f, 20), 20u);
  EXPECT_EQ(at<uint32_t>(f, 24), 10u);
  EXPECT_EQ(at<uint32_t>(f, 28), 5u);
  EXPECT_EQ(at<uint8_t>(f, 32), 2);  // u16
  EXPECT_EQ(at<uint8_t>(f, 33), 1);  // max-abs
  EXPECT_EQ(at<uint16_t>(f, 34), 8);
  EXPECT_EQ(at<uint16_t>(f, 36), 8);
  EXPECT_EQ(at<uint16_t>(f, 38), 4);
  EXPECT_EQ(at<uint32_t>(f, 40), 2u);
  EXPECT_EQ(at<uint32_t>(f, 44), 0u);
  EXPECT_EQ(at<double>(f, 48), 6.0);
  EXPECT_EQ(at<double>(f, 56), 1.0);  // spacing x
  EXPECT_EQ(at<uint8_t>(f, 80), 2);   // mm
  EXPECT_EQ(at<double>(f, 88 + 3 * 8), -14.5);  // voxel_to_world[0][3]: phantom origin at the centre
  EXPECT_EQ(at<double>(f, 216), 0.1);           // heart time step
  const uint32_t metadata_count = at<uint32_t>(f, 248);
  uint64_t pos = 252;
  for (uint32_t i = 0; i < metadata_count; ++i) {
    pos += 4 + at<uint32_t>(f, pos);
    pos += 4 + at<uint32_t>(f, pos);
  }
  ASSERT_EQ(pos + 4, header_size);
  EXPECT_EQ(at<uint32_t>(f, pos), crc(f, 0, pos));

  // Footer and GovIndex.
  const uint64_t footer = f.size() - 24;
  const uint8_t footer_magic[8] = {0x1A, 'M', 'V', 'D', 'I', 'D', 'X', '\n'};
  ASSERT_EQ(std::memcmp(f.data() + footer + 16, footer_magic, 8), 0);
  EXPECT_EQ(at<uint32_t>(f, footer + 12), crc(f, footer, 12));
  const uint64_t index = at<uint64_t>(f, footer);
  const uint32_t index_size = at<uint32_t>(f, footer + 8);
  ASSERT_EQ(index + index_size, footer);
  EXPECT_EQ(std::memcmp(f.data() + index, "MIDX", 4), 0);
  const uint32_t gov_count = at<uint32_t>(f, index + 4);
  ASSERT_EQ(gov_count, 3u);  // 2 + 2 + 1 steps
  ASSERT_EQ(index_size, 8 + 16 * gov_count + 4);
  EXPECT_EQ(at<uint32_t>(f, index + index_size - 4), crc(f, index, index_size - 4));

  // GOVs, step records, KeyBlock records.
  const uint64_t nb = 4 * 3 * 3;  // ceil(30/8) · ceil(20/8) · ceil(10/4)
  uint64_t expected_offset = header_size;
  uint32_t expected_step = 0;
  for (uint32_t g = 0; g < gov_count; ++g) {
    const uint64_t gov = at<uint64_t>(f, index + 8 + 16 * g);
    ASSERT_EQ(gov, expected_offset);
    EXPECT_EQ(at<uint32_t>(f, index + 16 + 16 * g), expected_step);
    EXPECT_EQ(std::memcmp(f.data() + gov, "MGOV", 4), 0);
    EXPECT_EQ(at<uint32_t>(f, gov + 4), g);
    EXPECT_EQ(at<uint32_t>(f, gov + 8), expected_step);
    const uint32_t steps = at<uint32_t>(f, gov + 12);
    const uint64_t gov_size = at<uint64_t>(f, gov + 16);
    const uint32_t keyblocks = at<uint32_t>(f, gov + 24);
    EXPECT_EQ(at<uint32_t>(f, gov + 44), crc(f, gov, 44));
    uint64_t rec = gov + 48;
    uint32_t defined = 0;
    for (uint32_t s = 0; s < steps; ++s) {
      EXPECT_EQ(at<uint32_t>(f, rec), expected_step + s);
      const uint32_t fresh = at<uint32_t>(f, rec + 4);
      const uint8_t coding = at<uint8_t>(f, rec + 8);
      const uint32_t table_size = at<uint32_t>(f, rec + 12);
      const uint64_t kb_size = at<uint64_t>(f, rec + 16);
      uint32_t c = crc(f, rec, 24);
      c = static_cast<uint32_t>(::crc32(c, f.data() + rec + 28, static_cast<uInt>(table_size + kb_size)));
      EXPECT_EQ(at<uint32_t>(f, rec + 24), c);
      std::vector<uint8_t> table(4 * nb);
      if (coding == 0) {
        ASSERT_EQ(table_size, 4 * nb);
        std::memcpy(table.data(), f.data() + rec + 28, table_size);
      } else {
        uLongf n = table.size();
        ASSERT_EQ(::uncompress(table.data(), &n, f.data() + rec + 28, table_size), Z_OK);
        ASSERT_EQ(n, table.size());
      }
      if (s == 0) {
        EXPECT_NE(coding, 2) << "a GOV first table is never a delta";
      }
      uint64_t kb = rec + 28 + table_size;
      for (uint32_t k = 0; k < fresh; ++k) {
        const uint8_t kind = at<uint8_t>(f, kb);
        ASSERT_TRUE(kind == 1 || kind == 2);
        EXPECT_EQ(at<uint16_t>(f, kb + 2), 0);
        EXPECT_LE(at<uint16_t>(f, kb + 4), 8);
        EXPECT_LE(at<uint16_t>(f, kb + 8), 4);
        const uint32_t lvn = at<uint32_t>(f, kb + 12);
        EXPECT_GE(lvn, expected_step + s);
        EXPECT_LT(lvn, expected_step + steps);
        kb += 24 + (kind == 2 ? at<uint64_t>(f, kb + 16) : 0);
      }
      ASSERT_EQ(kb, rec + 28 + table_size + kb_size);
      defined += fresh;
      rec = kb;
    }
    EXPECT_EQ(defined, keyblocks);
    ASSERT_EQ(rec, gov + gov_size);
    expected_offset = rec;
    expected_step += steps;
  }
  EXPECT_EQ(expected_offset, index);
  EXPECT_EQ(expected_step, 5u);
}

}  // namespace
