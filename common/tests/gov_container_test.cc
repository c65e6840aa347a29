#include "v4d/gov_container.h"

#include <gtest/gtest.h>

#include <cstring>

namespace v4d::gov {
namespace {

const Magics kTest{0x54564F47 /* "GOVT" */, 0x54584449 /* "IDXT" */, {0x1A, 'T', 'E', 'S', 'T', 'I', 'X', '\n'}};
const Magics kOther{0x564F474D, 0x5844494D, {0x1A, 'M', 'V', 'D', 'I', 'D', 'X', '\n'}};
constexpr uint32_t kRecord = 10;  // the test format's step records are 10 bytes

// A file of `govs` GOVs of `per_gov` steps (the last may be shorter), `steps` in all, after a
// 20-byte header; step record t is 10 bytes of value t.
std::vector<uint8_t> make_file(uint32_t steps, uint32_t per_gov, const Magics& magics = kTest) {
  auto out = produce_in_memory([&](const OutputSink& sink) {
    Writer w(magics, sink);
    EXPECT_TRUE(w.write_file_header(std::vector<uint8_t>(20, 0xEE)).ok());
  for (uint32_t first = 0; first < steps; first += per_gov) {
    const uint32_t count = std::min(per_gov, steps - first);
    EXPECT_TRUE(w.begin_gov(first).ok());
    for (uint32_t t = first; t < first + count; ++t) {
      EXPECT_TRUE(w.append(std::vector<uint8_t>(kRecord, uint8_t(t))).ok());
    }
    EXPECT_TRUE(w.end_gov(count, 100 + first).ok());
  }
  return w.finish();
  });
  EXPECT_TRUE(out.ok());
  return *out;
}

Layout layout_of(const std::vector<uint8_t>& file, uint32_t steps, uint32_t per_gov) {
  return {20, file.size(), steps, per_gov, kRecord};
}

TEST(GovContainer, given_written_file_expect_index_and_scan_to_find_the_same_govs) {
  const auto file = make_file(7, 3);
  auto source = make_memory_source(file);
  auto indexed = read_index(*source, layout_of(file, 7, 3), kTest);
  ASSERT_TRUE(indexed.ok()) << indexed.status().to_string();
  auto scanned = scan(*source, layout_of(file, 7, 3), kTest);
  ASSERT_TRUE(scanned.ok());
  ASSERT_EQ(indexed->size(), 3u);
  ASSERT_EQ(scanned->size(), 3u);
  for (size_t g = 0; g < 3; ++g) {
    EXPECT_EQ((*indexed)[g].offset, (*scanned)[g].offset);
    EXPECT_EQ((*indexed)[g].size, (*scanned)[g].size);
    EXPECT_EQ((*indexed)[g].first_step, 3 * g);
    EXPECT_EQ((*scanned)[g].item_count, 100 + 3 * g);
    auto h = read_gov_header(*source, (*indexed)[g], layout_of(file, 7, 3), kTest);
    ASSERT_TRUE(h.ok());
    EXPECT_EQ(h->gov_index, g);
    EXPECT_EQ(h->item_count, 100 + 3 * g);
  }
  EXPECT_EQ((*indexed)[2].step_count, 1u);
  EXPECT_EQ((*indexed)[0].offset, 20u);
  EXPECT_EQ((*indexed)[0].size, kGovHeaderSize + 3 * kRecord);
}

TEST(GovContainer, given_truncated_file_expect_index_error_and_scan_to_keep_every_complete_gov) {
  const auto file = make_file(8, 2);
  const uint64_t gov_size = kGovHeaderSize + 2 * kRecord;
  for (uint64_t cut = 20; cut < file.size(); ++cut) {
    std::vector<uint8_t> part(file.begin(), file.begin() + static_cast<ptrdiff_t>(cut));
    auto source = make_memory_source(part);
    EXPECT_FALSE(read_index(*source, layout_of(part, 8, 2), kTest).ok()) << cut;
    auto scanned = scan(*source, layout_of(part, 8, 2), kTest);
    ASSERT_TRUE(scanned.ok());
    EXPECT_EQ(scanned->size(), std::min<uint64_t>(4, (cut - 20) / gov_size)) << "cut at " << cut;
  }
}

TEST(GovContainer, given_damaged_gov_header_expect_scan_to_resynchronise_on_the_next) {
  auto file = make_file(6, 2);
  const size_t second = 20 + kGovHeaderSize + 2 * kRecord;
  file[second + 9] ^= 0x40;  // first_step of GOV 1: its CRC fails
  auto source = make_memory_source(file);
  auto spans = read_index(*source, layout_of(file, 6, 2), kTest);
  ASSERT_TRUE(spans.ok()) << "the index itself is intact";
  EXPECT_EQ(read_gov_header(*source, (*spans)[1], layout_of(file, 6, 2), kTest).status().code(),
            ErrorCode::kChecksumMismatch);
  auto scanned = scan(*source, layout_of(file, 6, 2), kTest);
  ASSERT_TRUE(scanned.ok());
  ASSERT_EQ(scanned->size(), 2u);
  EXPECT_EQ((*scanned)[0].first_step, 0u);
  EXPECT_EQ((*scanned)[1].first_step, 4u);
}

TEST(GovContainer, given_another_formats_magics_expect_nothing_found) {
  const auto file = make_file(4, 2, kOther);
  auto source = make_memory_source(file);
  EXPECT_EQ(read_index(*source, layout_of(file, 4, 2), kTest).status().field(), "footer_magic");
  auto scanned = scan(*source, layout_of(file, 4, 2), kTest);
  ASSERT_TRUE(scanned.ok());
  EXPECT_TRUE(scanned->empty());
}

TEST(GovContainer, given_index_that_disagrees_with_the_layout_expect_corrupt) {
  const auto file = make_file(6, 3);
  auto source = make_memory_source(file);
  // More steps declared than the index covers; a GOV longer than gov_length; a header elsewhere.
  EXPECT_EQ(read_index(*source, {20, file.size(), 7, 3, kRecord}, kTest).status().field(), "gov_count");
  EXPECT_EQ(read_index(*source, {20, file.size(), 6, 2, kRecord}, kTest).status().field(), "gov_first_step");
  EXPECT_EQ(read_index(*source, {16, file.size(), 6, 3, kRecord}, kTest).status().field(), "gov_offset");
  // A step record size the GOVs cannot hold.
  auto spans = read_index(*source, layout_of(file, 6, 3), kTest);
  ASSERT_TRUE(spans.ok());
  EXPECT_EQ(read_gov_header(*source, (*spans)[0], {20, file.size(), 6, 3, 100}, kTest).status().field(), "gov_size");
}

TEST(GovContainer, given_calls_out_of_order_expect_internal_errors) {
  const OutputSink nowhere{[](std::span<const uint8_t>) { return ok_status(); },
                           [](uint64_t, std::span<const uint8_t>) { return ok_status(); }};
  Writer w(kTest, nowhere);
  EXPECT_FALSE(w.begin_gov(0).ok()) << "the file header comes first";
  ASSERT_TRUE(w.write_file_header(std::vector<uint8_t>(4)).ok());
  EXPECT_FALSE(w.append(std::vector<uint8_t>(3)).ok());
  EXPECT_FALSE(w.end_gov(1, 0).ok());
  ASSERT_TRUE(w.begin_gov(0).ok());
  EXPECT_FALSE(w.finish().ok());
}

}  // namespace
}  // namespace v4d::gov
