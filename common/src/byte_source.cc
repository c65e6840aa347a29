#include "v4d/byte_source.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>

namespace v4d {
namespace {

Status past_end(uint64_t offset, uint64_t n, uint64_t size) {
  return Status(ErrorCode::kTruncated,
                "needs bytes " + std::to_string(offset) + ".." + std::to_string(offset + n) +
                    ", the data ends at " + std::to_string(size),
                static_cast<int64_t>(size));
}

class FileSource final : public ByteSource {
 public:
  FileSource(int fd, uint64_t size, std::filesystem::path path)
      : fd_(fd), size_(size), path_(std::move(path)) {}
  ~FileSource() override { ::close(fd_); }
  uint64_t size() const override { return size_; }
  Status read(uint64_t offset, std::span<uint8_t> out) const override {
    if (offset > size_ || out.size() > size_ - offset) return past_end(offset, out.size(), size_);
    size_t done = 0;
    while (done < out.size()) {
      const ssize_t n = ::pread(fd_, out.data() + done, out.size() - done,
                                static_cast<off_t>(offset + done));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        return Status(ErrorCode::kIoError,
                      "read failed on '" + path_.string() + "': " + std::strerror(errno));
      }
      if (n == 0) return past_end(offset, out.size(), offset + done);  // shrank under us
      done += static_cast<size_t>(n);
    }
    return ok_status();
  }

 private:
  int fd_;
  uint64_t size_;
  std::filesystem::path path_;
};

class MemorySource final : public ByteSource {
 public:
  explicit MemorySource(std::vector<uint8_t> bytes) : bytes_(std::move(bytes)) {}
  uint64_t size() const override { return bytes_.size(); }
  Status read(uint64_t offset, std::span<uint8_t> out) const override {
    if (offset > bytes_.size() || out.size() > bytes_.size() - offset) {
      return past_end(offset, out.size(), bytes_.size());
    }
    if (!out.empty()) std::memcpy(out.data(), bytes_.data() + offset, out.size());  // empty: data() may be null
    return ok_status();
  }

 private:
  std::vector<uint8_t> bytes_;
};

}  // namespace

Result<std::unique_ptr<ByteSource>> open_file_source(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    return Status(errno == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIoError,
                  "cannot open '" + path.string() + "': " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const bool directory = S_ISDIR(st.st_mode);
    ::close(fd);
    return Status(ErrorCode::kIoError,
                  "'" + path.string() + (directory ? "' is a directory" : "' is not a regular file"));
  }
  return std::unique_ptr<ByteSource>(new FileSource(fd, static_cast<uint64_t>(st.st_size), path));
}

std::unique_ptr<ByteSource> make_memory_source(std::vector<uint8_t> bytes) {
  return std::make_unique<MemorySource>(std::move(bytes));
}

Result<std::vector<uint8_t>> read_range(const ByteSource& source, uint64_t offset, uint64_t n,
                                        uint64_t max_bytes) {
  V4D_RETURN_ERROR_IF(n > max_bytes, ErrorCode::kLimitExceeded,
                      "a section of " + std::to_string(n) + " bytes exceeds the limit of " +
                          std::to_string(max_bytes),
                      static_cast<int64_t>(offset));
  if (offset > source.size() || n > source.size() - offset) return past_end(offset, n, source.size());
  std::vector<uint8_t> out(static_cast<size_t>(n));
  V4D_RETURN_IF_ERROR(source.read(offset, out));
  return out;
}

bool holds_bytes_at(const ByteSource& source, uint64_t offset, std::span<const uint8_t> bytes, std::vector<uint8_t>& scratch) {
  scratch.resize(bytes.size());
  return source.read(offset, scratch).ok() && std::equal(bytes.begin(), bytes.end(), scratch.begin());
}

Result<std::vector<uint8_t>> read_file(const std::filesystem::path& path, uint64_t max_bytes) {
  V4D_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> file, open_file_source(path));
  return read_range(*file, 0, file->size(), max_bytes);
}

}  // namespace v4d
