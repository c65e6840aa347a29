#include "v4d/status.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace v4d {
namespace {

TEST(Status, given_default_expect_ok) {
  Status s;
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.to_string(), "ok");
}

TEST(Status, given_format_error_expect_code_message_field_and_offset_in_text) {
  Status s(ErrorCode::kCorrupt, "bad magic", 0, "magic");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.to_string(), "corrupt: bad magic (field 'magic' at byte 0)");
  EXPECT_EQ(Status(ErrorCode::kTruncated, "short", 17).to_string(), "truncated: short (at byte 17)");
  EXPECT_EQ(Status(ErrorCode::kIoError, "disk").to_string(), "i/o error: disk");
}

TEST(Status, given_context_expect_prefix_and_location_kept) {
  Status s = Status(ErrorCode::kChecksumMismatch, "crc", 40, "crc32").with_context("a.mvd");
  EXPECT_EQ(s.message(), "a.mvd: crc");
  EXPECT_EQ(s.byte_offset(), 40);
  EXPECT_EQ(s.field(), "crc32");
  EXPECT_TRUE(Status().with_context("x").ok());
}

TEST(Status, every_code_has_a_distinct_name) {
  std::set<std::string> names;
  for (int c = 0; c <= static_cast<int>(ErrorCode::kInternal); ++c) {
    names.insert(error_code_name(static_cast<ErrorCode>(c)));
  }
  EXPECT_EQ(names.size(), static_cast<size_t>(ErrorCode::kInternal) + 1);
}

Result<int> half(int v) {
  V4D_RETURN_ERROR_IF(v % 2 != 0, ErrorCode::kInvalidArgument, "odd");
  return v / 2;
}

Result<int> quarter(int v) {
  V4D_ASSIGN_OR_RETURN(int h, half(v));
  V4D_ASSIGN_OR_RETURN(int q, half(h));
  return q;
}

TEST(Result, given_chain_expect_first_error_propagates) {
  EXPECT_EQ(*quarter(8), 2);
  auto r = quarter(6);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
}

TEST(Result, given_ok_status_expect_internal_error_not_a_value) {
  Result<int> r{Status()};
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInternal);
}

}  // namespace
}  // namespace v4d
