#include "v4d/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace v4d {
namespace {

Status os_error(const std::string& what, const std::filesystem::path& path) {
  return Status(ErrorCode::kIoError, what + " '" + path.string() + "': " + std::strerror(errno));
}

Status fsync_path(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return os_error("cannot open for fsync", path);
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0 && errno != EINVAL) return os_error("fsync failed on", path);  // EINVAL: not syncable
  return ok_status();
}

std::atomic<Durability> g_default_durability{Durability::kSynced};

}  // namespace

void set_default_durability(Durability durability) { g_default_durability.store(durability); }
Durability default_durability() { return g_default_durability.load(); }

Result<AtomicFile> AtomicFile::create(const std::filesystem::path& final_path) {
  V4D_RETURN_ERROR_IF(final_path.filename().empty(), ErrorCode::kInvalidArgument,
                      "output path '" + final_path.string() + "' names no file");
  std::filesystem::path dir = final_path.parent_path();
  if (dir.empty()) dir = ".";
  const std::string suffix = "-" + final_path.filename().string();
  std::string templ = (dir / (".v4d-XXXXXX" + suffix)).string();
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  const int fd = ::mkstemps(buf.data(), static_cast<int>(suffix.size()));
  if (fd < 0) return os_error("cannot create a temporary file in", dir);
  // mkstemps creates mode 0600; give the file the permissions an ordinary create would.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  (void)::fchmod(fd, 0666 & ~mask);
  return AtomicFile(final_path, std::filesystem::path(buf.data()), fd, default_durability());
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : final_path_(std::move(other.final_path_)),
      temp_path_(std::move(other.temp_path_)),
      fd_(other.fd_),
      durability_(other.durability_),
      committed_(other.committed_),
      written_(other.written_),
      flushed_(other.flushed_) {
  other.fd_ = -1;
  other.committed_ = true;  // the moved-from object owns nothing to clean up
}

AtomicFile& AtomicFile::operator=(AtomicFile&& other) noexcept {
  if (this != &other) {
    discard();
    final_path_ = std::move(other.final_path_);
    temp_path_ = std::move(other.temp_path_);
    fd_ = other.fd_;
    durability_ = other.durability_;
    committed_ = other.committed_;
    written_ = other.written_;
    flushed_ = other.flushed_;
    other.fd_ = -1;
    other.committed_ = true;
  }
  return *this;
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
  committed_ = true;
}

Status AtomicFile::write(std::span<const uint8_t> data) {
  V4D_RETURN_ERROR_IF(fd_ < 0, ErrorCode::kInternal, "write after commit");
  // At most 1 MiB per write(2): the kernel's copy into the page cache then runs from the CPU's
  // caches, and single calls of several MiB were measured to stall 3-7x longer now and then
  // (a 134 MB file written in 8 MiB calls took 0.03-0.2 s, in 1 MiB calls 0.03 s).
  constexpr size_t kMaxWrite = size_t{1} << 20;
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + done, std::min(data.size() - done, kMaxWrite));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return os_error("write failed on", temp_path_);
    done += static_cast<size_t>(n);
  }
  written_ += data.size();
  start_writeback();
  return ok_status();
}

void AtomicFile::start_writeback() {
#ifdef __linux__
  // Hand what was written so far to the kernel's writeback without waiting for it: the data
  // then reaches the disk while the caller computes the rest, and commit()'s fsync only waits
  // for the tail. Best effort: a failure here is caught by that fsync.
  constexpr uint64_t kWritebackChunk = uint64_t{8} << 20;
  if (durability_ == Durability::kSynced && written_ - flushed_ >= kWritebackChunk) {
    (void)::sync_file_range(fd_, static_cast<off_t>(flushed_), static_cast<off_t>(written_ - flushed_),
                            SYNC_FILE_RANGE_WRITE);
    flushed_ = written_;
  }
#endif
}

Status AtomicFile::write_at(uint64_t offset, std::span<const uint8_t> data) {
  V4D_RETURN_ERROR_IF(fd_ < 0, ErrorCode::kInternal, "write after commit");
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::pwrite(fd_, data.data() + done, data.size() - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return os_error("write failed on", temp_path_);
    done += static_cast<size_t>(n);
  }
  return ok_status();
}

Status AtomicFile::commit() {
  V4D_RETURN_ERROR_IF(committed_, ErrorCode::kInternal, "commit twice");
  if (fd_ >= 0) {
    const int rc = ::close(fd_);
    fd_ = -1;
    if (rc != 0) return os_error("close failed on", temp_path_);
  }
  const bool synced = durability_ == Durability::kSynced;
  // Reopen by name: another library may have replaced the file we created.
  if (synced) V4D_RETURN_IF_ERROR(fsync_path(temp_path_, O_RDONLY));
  if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0) {
    return os_error("cannot rename '" + temp_path_.string() + "' to", final_path_);
  }
  committed_ = true;
  if (!synced) return ok_status();
  std::filesystem::path dir = final_path_.parent_path();
  return fsync_path(dir.empty() ? "." : dir, O_RDONLY | O_DIRECTORY);
}

Status write_file_atomically(const std::filesystem::path& path, std::span<const uint8_t> data) {
  V4D_ASSIGN_OR_RETURN(AtomicFile file, AtomicFile::create(path));
  V4D_RETURN_IF_ERROR(file.write(data));
  return file.commit();
}

}  // namespace v4d
