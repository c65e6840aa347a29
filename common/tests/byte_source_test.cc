#include "v4d/byte_source.h"

#include <gtest/gtest.h>

#include "test_util.h"
#include "v4d/atomic_file.h"

namespace v4d {
namespace {

using testing::TempDir;

TEST(ByteSource, given_reads_inside_and_past_the_end_expect_bytes_or_truncated) {
  TempDir dir;
  ASSERT_TRUE(write_file_atomically(dir / "f", std::vector<uint8_t>{1, 2, 3, 4, 5}).ok());
  auto file = open_file_source(dir / "f");
  ASSERT_TRUE(file.ok());
  auto memory = make_memory_source({1, 2, 3, 4, 5});
  for (const ByteSource* s : {file->get(), memory.get()}) {
    EXPECT_EQ(s->size(), 5u);
    std::vector<uint8_t> two(2);
    ASSERT_TRUE(s->read(3, two).ok());
    EXPECT_EQ(two, (std::vector<uint8_t>{4, 5}));
    Status past = s->read(4, two);
    EXPECT_EQ(past.code(), ErrorCode::kTruncated);
    EXPECT_EQ(past.byte_offset(), 5);
    EXPECT_EQ(read_range(*s, 1, 3)->size(), 3u);
    EXPECT_EQ(read_range(*s, 0, 5, 4).status().code(), ErrorCode::kLimitExceeded);
    EXPECT_EQ(read_range(*s, 6, 1).status().code(), ErrorCode::kTruncated);
  }
  EXPECT_EQ(open_file_source(dir / "absent").status().code(), ErrorCode::kNotFound);
}

TEST(ReadFile, given_missing_or_oversized_file_expect_clear_error) {
  TempDir dir;
  EXPECT_EQ(read_file(dir / "absent").status().code(), ErrorCode::kNotFound);
  ASSERT_TRUE(write_file_atomically(dir / "big", std::vector<uint8_t>(100)).ok());
  EXPECT_EQ(read_file(dir / "big", 99).status().code(), ErrorCode::kLimitExceeded);
  EXPECT_EQ(read_file(dir / "big", 100)->size(), 100u);
}

}  // namespace
}  // namespace v4d
