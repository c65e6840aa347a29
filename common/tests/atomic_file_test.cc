#include "v4d/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include "test_util.h"

namespace v4d {
namespace {

using testing::TempDir;

std::span<const uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

TEST(AtomicFile, given_commit_expect_final_file_with_content_and_no_temporary) {
  TempDir dir;
  const auto path = dir / "out.bin";
  auto file = AtomicFile::create(path);
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->temp_path().parent_path(), dir.path());
  EXPECT_TRUE(file->temp_path().string().ends_with("out.bin"));  // keeps the extension
  ASSERT_TRUE(file->write(bytes_of("hello ")).ok());
  ASSERT_TRUE(file->write(bytes_of("world")).ok());
  EXPECT_FALSE(std::filesystem::exists(path));  // nothing under the final name before commit
  ASSERT_TRUE(file->commit().ok());
  const std::string expected = "hello world";
  EXPECT_EQ(testing::read_bytes(path), std::vector<uint8_t>(expected.begin(), expected.end()));
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.bin"});
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_NE(st.st_mode & S_IRGRP, 0u) << "permissions follow the umask, not mkstemp's 0600";
}

TEST(AtomicFile, given_write_at_expect_bytes_overwritten_and_appends_continue_at_the_end) {
  TempDir dir;
  const auto path = dir / "patched.bin";
  auto file = AtomicFile::create(path);
  ASSERT_TRUE(file.ok());
  ASSERT_TRUE(file->write(bytes_of("....body")).ok());
  ASSERT_TRUE(file->write_at(0, bytes_of("head")).ok());
  ASSERT_TRUE(file->write(bytes_of("!")).ok());
  ASSERT_TRUE(file->commit().ok());
  const std::string expected = "headbody!";
  EXPECT_EQ(testing::read_bytes(path), std::vector<uint8_t>(expected.begin(), expected.end()));
}

TEST(AtomicFile, given_no_commit_expect_old_file_untouched_and_temporary_removed) {
  TempDir dir;
  const auto path = dir / "keep.txt";
  ASSERT_TRUE(write_file_atomically(path, bytes_of("old")).ok());
  {
    auto file = AtomicFile::create(path);
    ASSERT_TRUE(file.ok());
    ASSERT_TRUE(file->write(bytes_of("half-written new content")).ok());
    // destroyed without commit: as if the writer failed half way
  }
  EXPECT_EQ(testing::read_bytes(path), std::vector<uint8_t>({'o', 'l', 'd'}));
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"keep.txt"});
}

TEST(AtomicFile, given_file_written_by_name_expect_commit_publishes_it) {
  TempDir dir;
  auto file = AtomicFile::create(dir / "lib.dat");
  ASSERT_TRUE(file.ok());
  testing::write_bytes(file->temp_path(), {1, 2, 3});  // a library writing the path itself
  ASSERT_TRUE(file->commit().ok());
  EXPECT_EQ(testing::read_bytes(dir / "lib.dat"), (std::vector<uint8_t>{1, 2, 3}));
}

TEST(AtomicFile, given_unsynced_default_expect_same_atomic_publish_of_a_multi_chunk_write) {
  TempDir dir;
  // Over 1 MiB and not a multiple of it: write() splits it into pieces.
  std::vector<uint8_t> bytes((size_t{3} << 20) + 7);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<uint8_t>(i * 2654435761u >> 24);
  set_default_durability(Durability::kUnsynced);
  auto file = AtomicFile::create(dir / "fast.dat");
  set_default_durability(Durability::kSynced);  // later files are not affected by this one
  ASSERT_TRUE(file.ok());
  ASSERT_TRUE(file->write(bytes).ok());
  EXPECT_EQ(dir.entries().size(), 1u);  // only the temporary name so far
  EXPECT_FALSE(std::filesystem::exists(dir / "fast.dat"));
  ASSERT_TRUE(file->commit().ok());
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"fast.dat"});
  EXPECT_EQ(testing::read_bytes(dir / "fast.dat"), bytes);
  EXPECT_EQ(default_durability(), Durability::kSynced);
}

TEST(AtomicFile, given_missing_folder_expect_io_error) {
  TempDir dir;
  auto file = AtomicFile::create(dir / "no" / "such" / "dir" / "x");
  ASSERT_FALSE(file.ok());
  EXPECT_EQ(file.status().code(), ErrorCode::kIoError);
}


}  // namespace
}  // namespace v4d
