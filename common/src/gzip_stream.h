// A gzip member (RFC 1952, as gzip and libnifti's znz write it: zlib's default level, no name,
// no time) deflated by zlib into a sink, so that a failed write reports what the sink reports
// (an AtomicFile: the output's name and the OS reason).
#ifndef V4D_SRC_GZIP_STREAM_H_
#define V4D_SRC_GZIP_STREAM_H_

#include <zlib.h>

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "v4d/status.h"

namespace v4d {

class GzipStream {
 public:
  using Sink = std::function<Status(std::span<const uint8_t>)>;
  explicit GzipStream(Sink sink);
  ~GzipStream();
  GzipStream(const GzipStream&) = delete;
  GzipStream& operator=(const GzipStream&) = delete;

  Status write(std::span<const uint8_t> bytes) { return deflate_into_sink(bytes, Z_NO_FLUSH); }
  Status finish() { return deflate_into_sink({}, Z_FINISH); }

 private:
  Status deflate_into_sink(std::span<const uint8_t> bytes, int flush);

  Sink sink_;
  z_stream z_{};
  int init_rc_ = Z_STREAM_ERROR;
  std::vector<uint8_t> buffer_ = std::vector<uint8_t>(size_t{1} << 18);
};

}  // namespace v4d

#endif  // V4D_SRC_GZIP_STREAM_H_
