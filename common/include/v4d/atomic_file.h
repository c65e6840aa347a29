// Atomic file output: write to a temporary name in the destination's folder, fsync, rename.
// A reader of the final name sees either the old file or the complete new one, never a half.
// The fsyncs (what makes that hold across a power cut, not only across a crash or kill of the
// writer) can be switched off process-wide, as gzip does by default (its --synchronous).
//
// What the destination is decides how it is written:
//   - a regular file, or a name that does not exist yet: atomically, as above; an existing file
//     keeps its permission bits;
//   - a symbolic link (a chain of them): the file it points to is replaced atomically and the
//     link stays a link, as `sed -i --follow-symlinks` and editors do;
//   - a stream, written in place with no temporary file and no rename: "-" (standard output),
//     /dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N, and anything that is a character
//     device (/dev/null, a terminal), a FIFO or a socket;
//   - a directory or a block device is refused (kInvalidArgument) before anything is written.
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

// Installs handlers for SIGINT, SIGTERM, SIGHUP, SIGQUIT and SIGPIPE that remove every
// temporary file of an AtomicFile not yet committed, then end the process by the same signal
// (as gzip removes its partial output). A signal that the process ignores stays ignored. Meant
// for programs; a library leaves signals alone.
void remove_temporaries_on_signals();

// Whether AtomicFile::create(path) would write a stream in place (above): "-", a descriptor
// name, or an existing character device, FIFO or socket.
bool is_stream_destination(const std::filesystem::path& path);

class AtomicFile {
 public:
  // Creates an empty temporary file beside `final_path`. The temporary name ends with the final
  // file name, so libraries that pick a format by extension (".nii.gz") may write it by name.
  static Result<AtomicFile> create(const std::filesystem::path& final_path);

  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&& other) noexcept;
  // Removes the temporary file unless commit() succeeded.
  ~AtomicFile();

  // The name to write by (a library that opens files by name): the temporary file, or the
  // stream itself.
  const std::filesystem::path& temp_path() const { return temp_path_; }
  // The file that commit() replaces: the path given, or the file its symbolic links point to.
  const std::filesystem::path& final_path() const { return final_path_; }
  // Whether the destination is a stream (above): bytes go straight to it, and write_at works
  // only where the stream can seek.
  bool is_stream() const { return stream_; }

  // Appends bytes at the end of the temporary file (when synced, starting the kernel's writeback
  // of every 8 MiB, so that commit() waits less).
  Status write(std::span<const uint8_t> data);
  // Overwrites bytes already written (at `offset` from the start), leaving the write position at
  // the end: for headers whose sizes are known only after what follows them.
  Status write_at(uint64_t offset, std::span<const uint8_t> data);
  // Flushes the temporary file to disk (fsync), renames it to the final name, and fsyncs the
  // folder; without the fsyncs when created kUnsynced. Also valid after another library wrote
  // temp_path() by name. A stream is only closed.
  Status commit();

 private:
  AtomicFile() = default;
  // Creates the temporary file beside final_path_ with the permission bits `mode`, or (mode < 0)
  // those an ordinary create would give.
  Status create_temporary(int mode);
  void take(AtomicFile& other);
  void discard();
  void start_writeback();
  Status os_error(const char* what) const;

  std::filesystem::path requested_path_;  // as the caller named it: what errors name
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  int fd_ = -1;
  int temporary_slot_ = -1;  // its entry for remove_temporaries_on_signals()
  bool stream_ = false;
  Durability durability_ = Durability::kSynced;
  bool committed_ = false;
  uint64_t written_ = 0;  // bytes appended by write()
  uint64_t flushed_ = 0;  // of those, handed to the kernel's writeback
};

// Writes `data` to `path` atomically.
Status write_file_atomically(const std::filesystem::path& path, std::span<const uint8_t> data);

}  // namespace v4d

#endif  // V4D_ATOMIC_FILE_H_
