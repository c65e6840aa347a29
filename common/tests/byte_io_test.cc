#include "v4d/byte_io.h"

#include <gtest/gtest.h>

#include <cmath>

namespace v4d {
namespace {

TEST(ByteWriter, writes_little_endian) {
  ByteWriter w;
  w.u8(0x01);
  w.u16(0x0302);
  w.u32(0x07060504);
  w.u64(0x0f0e0d0c0b0a0908ull);
  const std::vector<uint8_t> expected = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  EXPECT_EQ(std::vector<uint8_t>(w.data().begin(), w.data().end()), expected);
}

TEST(ByteWriter, given_patch_expect_bytes_replaced_in_place) {
  ByteWriter w;
  w.u32(0);
  w.u64(0);
  w.patch_u32(0, 0xAABBCCDD);
  w.patch_u64(4, 0x1122334455667788ull);
  ByteReader r(w.data());
  EXPECT_EQ(r.u32("a"), 0xAABBCCDDu);
  EXPECT_EQ(r.u64("b"), 0x1122334455667788ull);
}

TEST(ByteReader, round_trips_every_type) {
  ByteWriter w;
  w.i16(-2);
  w.i32(-300000);
  w.i64(-5000000000ll);
  w.f32(3.25f);
  w.f64(-1e300);
  w.f32(std::nanf(""));
  w.bytes(std::vector<uint8_t>{9, 8, 7});
  w.zeros(2);
  ByteReader r(w.data());
  EXPECT_EQ(r.i16("a"), -2);
  EXPECT_EQ(r.i32("b"), -300000);
  EXPECT_EQ(r.i64("c"), -5000000000ll);
  EXPECT_EQ(r.f32("d"), 3.25f);
  EXPECT_EQ(r.f64("e"), -1e300);
  EXPECT_TRUE(std::isnan(r.f32("f")));
  auto b = r.bytes(3, "g");
  EXPECT_EQ(std::vector<uint8_t>(b.begin(), b.end()), (std::vector<uint8_t>{9, 8, 7}));
  r.skip(2, "h");
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.remaining(), 0u);
}

TEST(ByteReader, given_short_data_expect_truncated_with_field_and_absolute_offset) {
  const std::vector<uint8_t> data = {1, 2, 3};
  ByteReader r(data, 1000);
  EXPECT_EQ(r.u16("first"), 0x0201);
  EXPECT_EQ(r.u32("count"), 0u);  // only 1 byte left
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kTruncated);
  EXPECT_EQ(r.status().field(), "count");
  EXPECT_EQ(r.status().byte_offset(), 1002);
}

TEST(ByteReader, given_error_expect_it_sticks_and_later_reads_return_zero) {
  const std::vector<uint8_t> data = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  ByteReader r(data);
  r.u64("too big");
  EXPECT_EQ(r.u8("after"), 0u);  // a byte is there, but the reader has failed
  EXPECT_TRUE(r.bytes(1, "after").empty());
  EXPECT_EQ(r.status().field(), "too big");  // the first error is kept
}

TEST(ByteReader, given_reserved_field_set_expect_corrupt) {
  const std::vector<uint8_t> data = {0, 0, 1, 0};
  ByteReader r(data, 16);
  EXPECT_TRUE(r.reserved_zero(r.u16("reserved0"), "reserved0"));
  EXPECT_FALSE(r.reserved_zero(r.u16("reserved1"), "reserved1"));
  EXPECT_EQ(r.status().code(), ErrorCode::kCorrupt);
  EXPECT_EQ(r.status().message(), "reserved, must be zero");
  EXPECT_EQ(r.status().field(), "reserved1");
}

TEST(ByteReader, given_failed_check_expect_the_given_code) {
  const std::vector<uint8_t> data = {5};
  ByteReader r(data);
  const uint8_t v = r.u8("version");
  EXPECT_FALSE(r.check(v <= 2, ErrorCode::kUnsupported, "version", "unknown version"));
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
}

}  // namespace
}  // namespace v4d

namespace v4d {
namespace {

TEST(ByteReader, given_varints_expect_round_trip_and_overlong_ones_rejected) {
  ByteWriter w;
  const uint64_t values[] = {0, 1, 127, 128, 300, 1ull << 35, UINT64_MAX};
  for (uint64_t v : values) w.varint(v);
  EXPECT_EQ(w.size(), 1u + 1 + 1 + 2 + 2 + 6 + 10);
  ByteReader r(w.data());
  for (uint64_t v : values) EXPECT_EQ(r.varint("v"), v);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.remaining(), 0u);

  const std::vector<uint8_t> too_big = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x02};
  ByteReader big(too_big);
  (void)big.varint("v");
  EXPECT_EQ(big.status().code(), ErrorCode::kCorrupt);
  const std::vector<uint8_t> cut = {0x80, 0x80};
  ByteReader short_read(cut, 100);
  (void)short_read.varint("key");
  EXPECT_EQ(short_read.status().code(), ErrorCode::kTruncated);
  EXPECT_EQ(short_read.status().field(), "key");
}

}  // namespace
}  // namespace v4d
