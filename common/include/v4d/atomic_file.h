// Atomic file output: write to a temporary name in the destination's folder, fsync, rename.
// A reader of the final name sees either the old file or the complete new one, never a half.
// The fsyncs (what makes that hold across a power cut, not only across a crash or kill of the
// writer) can be switched off process-wide, as gzip does by default (its --synchronous).
#ifndef V4D_ATOMIC_FILE_H_
#define V4D_ATOMIC_FILE_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>

#include "v4d/status.h"

namespace v4d {

// Whether commit() waits until the file and its folder entry are on disk.
enum class Durability {
  kSynced,    // fsync the file, rename, fsync the folder (the library's default)
  kUnsynced,  // rename only: still atomic for readers and against the writer dying, but a
              // power cut soon after may leave the old file, an empty one, or a partial one
};
// Applies to AtomicFiles created afterwards. Meant for programs (the v4d tool's --sync).
void set_default_durability(Durability durability);
Durability default_durability();

class AtomicFile {
 public:
  // Creates an empty temporary file beside `final_path`. The temporary name ends with the final
  // file name, so libraries that pick a format by extension (".nii.gz") may write it by name.
  static Result<AtomicFile> create(const std::filesystem::path& final_path);

  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&& other) noexcept;
  // Removes the temporary file unless commit() succeeded.
  ~AtomicFile();

  const std::filesystem::path& temp_path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }

  // Appends bytes at the end of the temporary file (when synced, starting the kernel's writeback
  // of every 8 MiB, so that commit() waits less).
  Status write(std::span<const uint8_t> data);
  // Overwrites bytes already written (at `offset` from the start), leaving the write position at
  // the end: for headers whose sizes are known only after what follows them.
  Status write_at(uint64_t offset, std::span<const uint8_t> data);
  // Flushes the temporary file to disk (fsync), renames it to the final name, and fsyncs the
  // folder; without the fsyncs when created kUnsynced. Also valid after another library wrote
  // temp_path() by name.
  Status commit();

 private:
  AtomicFile(std::filesystem::path final_path, std::filesystem::path temp_path, int fd, Durability durability)
      : final_path_(std::move(final_path)), temp_path_(std::move(temp_path)), fd_(fd), durability_(durability) {}
  void discard();
  void start_writeback();

  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  int fd_ = -1;
  Durability durability_ = Durability::kSynced;
  bool committed_ = false;
  uint64_t written_ = 0;  // bytes appended by write()
  uint64_t flushed_ = 0;  // of those, handed to the kernel's writeback
};

// Writes `data` to `path` atomically.
Status write_file_atomically(const std::filesystem::path& path, std::span<const uint8_t> data);

}  // namespace v4d

#endif  // V4D_ATOMIC_FILE_H_
