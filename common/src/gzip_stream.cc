#include "gzip_stream.h"

#include <algorithm>
#include <string>
#include <utility>

namespace v4d {

GzipStream::GzipStream(Sink sink) : sink_(std::move(sink)) {
  init_rc_ = deflateInit2(&z_, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
}

GzipStream::~GzipStream() {
  if (init_rc_ == Z_OK) deflateEnd(&z_);
}

Status GzipStream::deflate_into_sink(std::span<const uint8_t> bytes, int flush) {
  V4D_RETURN_ERROR_IF(init_rc_ != Z_OK, ErrorCode::kIoError,
                      std::string("zlib cannot start a gzip stream: ") + zError(init_rc_));
  size_t done = 0;
  int rc = Z_OK;
  do {
    // avail_in is 32 bits: feed at most 1 GiB at a time.
    const size_t chunk = std::min<size_t>(bytes.size() - done, size_t{1} << 30);
    z_.next_in = const_cast<Bytef*>(bytes.data() + done);
    z_.avail_in = static_cast<uInt>(chunk);
    do {
      z_.next_out = buffer_.data();
      z_.avail_out = static_cast<uInt>(buffer_.size());
      rc = deflate(&z_, flush);
      V4D_RETURN_ERROR_IF(rc == Z_STREAM_ERROR, ErrorCode::kInternal, "zlib deflate failed");
      const size_t produced = buffer_.size() - z_.avail_out;
      if (produced > 0) V4D_RETURN_IF_ERROR(sink_({buffer_.data(), produced}));
    } while (z_.avail_out == 0 || (flush == Z_FINISH && rc != Z_STREAM_END));
    done += chunk;
  } while (done < bytes.size());
  return ok_status();
}

}  // namespace v4d
