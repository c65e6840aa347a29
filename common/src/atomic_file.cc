#include "v4d/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "temporary_files.h"

namespace v4d {
namespace {

Status fsync_path(const std::filesystem::path& path, int flags, const std::filesystem::path& named) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return Status(ErrorCode::kIoError, "cannot open '" + path.string() + "' for fsync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int fsync_errno = errno;
  ::close(fd);
  if (rc != 0 && fsync_errno != EINVAL) {  // EINVAL: not syncable
    return Status(ErrorCode::kIoError, "fsync failed on '" + named.string() + "': " + std::strerror(fsync_errno));
  }
  return ok_status();
}

std::atomic<Durability> g_default_durability{Durability::kSynced};

// "-", /dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N: a descriptor the process holds.
std::optional<int> inherited_descriptor(const std::string& path) {
  if (path == "-" || path == "/dev/stdout") return 1;
  if (path == "/dev/stderr") return 2;
  for (std::string_view prefix : {"/dev/fd/", "/proc/self/fd/"}) {
    if (!path.starts_with(prefix)) continue;
    int fd = -1;
    const char* first = path.data() + prefix.size();
    const char* last = path.data() + path.size();
    const auto [end, ec] = std::from_chars(first, last, fd);
    if (ec == std::errc() && end == last && first != last) return fd;
  }
  return std::nullopt;
}

// The file a write through `path` replaces: its chain of symbolic links followed (each target
// relative to its link's folder), as `sed -i --follow-symlinks` does.
Result<std::filesystem::path> follow_symlinks(std::filesystem::path path) {
  constexpr int kMaxLinks = 40;  // as the kernel's ELOOP limit
  for (int links = 0; links < kMaxLinks; ++links) {
    std::error_code ec;
    if (!std::filesystem::is_symlink(std::filesystem::symlink_status(path, ec))) return path;
    const std::filesystem::path target = std::filesystem::read_symlink(path, ec);
    V4D_RETURN_ERROR_IF(ec, ErrorCode::kIoError, "cannot read the link '" + path.string() + "': " + ec.message());
    path = target.is_absolute() ? target : path.parent_path() / target;
  }
  return Status(ErrorCode::kInvalidArgument, "too many levels of symbolic links at '" + path.string() + "'");
}

}  // namespace

void set_default_durability(Durability durability) { g_default_durability.store(durability); }
Durability default_durability() { return g_default_durability.load(); }

namespace {

// A character device, FIFO or socket: written in place.
bool is_stream_mode(mode_t mode) { return S_ISCHR(mode) || S_ISFIFO(mode) || S_ISSOCK(mode); }

}  // namespace

bool is_stream_destination(const std::filesystem::path& path) {
  if (inherited_descriptor(path.string())) return true;
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && is_stream_mode(st.st_mode);
}

Status AtomicFile::os_error(const char* what) const {
  return Status(ErrorCode::kIoError, std::string(what) + " '" + requested_path_.string() + "': " + std::strerror(errno));
}

Result<AtomicFile> AtomicFile::create(const std::filesystem::path& path) {
  V4D_RETURN_ERROR_IF(path.filename().empty(), ErrorCode::kInvalidArgument,
                      "output path '" + path.string() + "' names no file");
  AtomicFile file;
  file.requested_path_ = path;
  file.durability_ = default_durability();
  if (const auto inherited = inherited_descriptor(path.string())) {
    file.fd_ = ::fcntl(*inherited, F_DUPFD_CLOEXEC, 3);
    if (file.fd_ < 0) return file.os_error("cannot write to");
    file.stream_ = true;
    file.final_path_ = path;
    file.temp_path_ = "/dev/fd/" + std::to_string(file.fd_);
    return file;
  }
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;  // through any links
  V4D_RETURN_ERROR_IF(exists && S_ISDIR(st.st_mode), ErrorCode::kInvalidArgument,
                      "output '" + path.string() + "' is a directory");
  V4D_RETURN_ERROR_IF(exists && S_ISBLK(st.st_mode), ErrorCode::kInvalidArgument,
                      "output '" + path.string() + "' is a block device: v4d does not write to disks");
  if (exists && is_stream_mode(st.st_mode)) {
    file.fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (file.fd_ < 0) return file.os_error("cannot open for writing");
    file.stream_ = true;
    file.final_path_ = file.temp_path_ = path;
    return file;
  }
  V4D_ASSIGN_OR_RETURN(file.final_path_, follow_symlinks(path));
  V4D_RETURN_IF_ERROR(file.create_temporary(exists ? static_cast<int>(st.st_mode & 07777) : -1));
  return file;
}

Status AtomicFile::create_temporary(int mode) {
  std::filesystem::path dir = final_path_.parent_path();
  if (dir.empty()) dir = ".";
  const std::string suffix = "-" + final_path_.filename().string();
  std::string templ = (dir / (".v4d-XXXXXX" + suffix)).string();
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  fd_ = ::mkstemps(buf.data(), static_cast<int>(suffix.size()));
  if (fd_ < 0) {
    return Status(ErrorCode::kIoError, "cannot write '" + requested_path_.string() + "': creating a file in '" +
                                           dir.string() + "' failed: " + std::strerror(errno));
  }
  temp_path_ = buf.data();
  temporary_slot_ = detail::register_temporary(buf.data());
  if (mode < 0) {  // mkstemps creates mode 0600; give the file the permissions a create would
    const mode_t mask = ::umask(0);
    ::umask(mask);
    mode = static_cast<int>(0666 & ~mask);
  }
  (void)::fchmod(fd_, static_cast<mode_t>(mode));
  return ok_status();
}

void AtomicFile::take(AtomicFile& other) {
  requested_path_ = std::move(other.requested_path_);
  final_path_ = std::move(other.final_path_);
  temp_path_ = std::move(other.temp_path_);
  fd_ = std::exchange(other.fd_, -1);
  temporary_slot_ = std::exchange(other.temporary_slot_, -1);
  stream_ = other.stream_;
  durability_ = other.durability_;
  committed_ = std::exchange(other.committed_, true);  // the moved-from object owns nothing
  written_ = other.written_;
  flushed_ = other.flushed_;
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept { take(other); }

AtomicFile& AtomicFile::operator=(AtomicFile&& other) noexcept {
  if (this != &other) {
    discard();
    take(other);
  }
  return *this;
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!committed_ && !stream_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
  detail::unregister_temporary(std::exchange(temporary_slot_, -1));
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
    if (n <= 0) return os_error("write failed on");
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
  if (!stream_ && durability_ == Durability::kSynced && written_ - flushed_ >= kWritebackChunk) {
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
    if (n < 0 && errno == ESPIPE) {
      return Status(ErrorCode::kUnsupported, "'" + requested_path_.string() +
                                                 "' is a stream: bytes written cannot be rewritten");
    }
    if (n <= 0) return os_error("write failed on");
    done += static_cast<size_t>(n);
  }
  return ok_status();
}

Status AtomicFile::commit() {
  V4D_RETURN_ERROR_IF(committed_, ErrorCode::kInternal, "commit twice");
  if (fd_ >= 0) {
    const int rc = ::close(fd_);
    fd_ = -1;
    if (rc != 0) return os_error("close failed on");
  }
  if (stream_) {
    committed_ = true;
    return ok_status();
  }
  const bool synced = durability_ == Durability::kSynced;
  // Reopen by name: another library may have replaced the file we created.
  if (synced) V4D_RETURN_IF_ERROR(fsync_path(temp_path_, O_RDONLY, requested_path_));
  if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0) return os_error("cannot put in place");
  committed_ = true;
  detail::unregister_temporary(std::exchange(temporary_slot_, -1));
  if (!synced) return ok_status();
  std::filesystem::path dir = final_path_.parent_path();
  return fsync_path(dir.empty() ? "." : dir, O_RDONLY | O_DIRECTORY, requested_path_);
}

Status write_file_atomically(const std::filesystem::path& path, std::span<const uint8_t> data) {
  V4D_ASSIGN_OR_RETURN(AtomicFile file, AtomicFile::create(path));
  V4D_RETURN_IF_ERROR(file.write(data));
  return file.commit();
}

}  // namespace v4d
