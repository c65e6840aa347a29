#include "v4d/deflate.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <memory>
#include <limits>
#include <string>

namespace v4d {
namespace {

// zlib counts in uInt (32 bits): feed larger buffers in pieces.
constexpr size_t kMaxChunk = std::numeric_limits<uInt>::max();

// Setting up a deflate stream allocates and clears ~270 KiB; for the small buffers of block
// payloads that costs more than the compression. Each thread keeps one stream per level and
// resets it between uses (same output as a fresh stream: deflateReset restarts the state).
class DeflateStreams {
 public:
  ~DeflateStreams() {
    for (auto& s : streams_) {
      if (s) deflateEnd(s.get());
    }
  }
  z_stream* get(int level) {
    auto& s = streams_[level];
    if (!s) {
      s = std::make_unique<z_stream>();
      if (deflateInit(s.get(), level) != Z_OK) {
        s.reset();
        return nullptr;
      }
    } else if (deflateReset(s.get()) != Z_OK) {
      return nullptr;
    }
    return s.get();
  }

 private:
  std::array<std::unique_ptr<z_stream>, 10> streams_;
};

class InflateStream {
 public:
  ~InflateStream() {
    if (stream_) inflateEnd(stream_.get());
  }
  z_stream* get() {
    if (!stream_) {
      stream_ = std::make_unique<z_stream>();
      if (inflateInit(stream_.get()) != Z_OK) {
        stream_.reset();
        return nullptr;
      }
    } else if (inflateReset(stream_.get()) != Z_OK) {
      return nullptr;
    }
    return stream_.get();
  }

 private:
  std::unique_ptr<z_stream> stream_;
};

thread_local DeflateStreams t_deflate;
thread_local InflateStream t_inflate;

}  // namespace

Result<std::vector<uint8_t>> deflate_compress(std::span<const uint8_t> data, int level) {
  V4D_RETURN_ERROR_IF(level < 0 || level > 9, ErrorCode::kInvalidArgument,
                      "deflate level must be 0..9, got " + std::to_string(level));
  z_stream* stream = t_deflate.get(level);
  V4D_RETURN_ERROR_IF(stream == nullptr, ErrorCode::kInternal, "deflateInit failed");
  z_stream& zs = *stream;
  std::vector<uint8_t> out(deflateBound(&zs, static_cast<uLong>(std::min(data.size(), kMaxChunk))) + 64);
  size_t in_pos = 0, out_pos = 0;
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (out.size() - out_pos < 64) out.resize(out.size() * 2);
    const size_t in_chunk = std::min(data.size() - in_pos, kMaxChunk);
    const size_t out_chunk = std::min(out.size() - out_pos, kMaxChunk);
    zs.next_in = const_cast<Bytef*>(data.data() + in_pos);
    zs.avail_in = static_cast<uInt>(in_chunk);
    zs.next_out = out.data() + out_pos;
    zs.avail_out = static_cast<uInt>(out_chunk);
    const bool last = in_pos + in_chunk == data.size();
    rc = deflate(&zs, last ? Z_FINISH : Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
      return Status(ErrorCode::kInternal, "deflate failed: " + std::to_string(rc));
    }
    in_pos += in_chunk - zs.avail_in;
    out_pos += out_chunk - zs.avail_out;
  }
  out.resize(out_pos);
  return out;
}

Status inflate_exact(std::span<const uint8_t> compressed, std::span<uint8_t> out,
                     uint64_t base_offset) {
  z_stream* stream = t_inflate.get();
  V4D_RETURN_ERROR_IF(stream == nullptr, ErrorCode::kInternal, "inflateInit failed");
  z_stream& zs = *stream;
  size_t in_pos = 0, out_pos = 0;
  int rc = Z_OK;
  uint8_t overflow_probe = 0;
  while (true) {
    const size_t in_chunk = std::min(compressed.size() - in_pos, kMaxChunk);
    const bool out_full = out_pos == out.size();
    // Once the declared size is reached, offer one spare byte: if zlib fills it, the stream
    // inflates past the declared size.
    const size_t out_chunk = out_full ? 1 : std::min(out.size() - out_pos, kMaxChunk);
    zs.next_in = const_cast<Bytef*>(compressed.data() + in_pos);
    zs.avail_in = static_cast<uInt>(in_chunk);
    zs.next_out = out_full ? &overflow_probe : out.data() + out_pos;
    zs.avail_out = static_cast<uInt>(out_chunk);
    rc = inflate(&zs, Z_NO_FLUSH);
    const size_t consumed = in_chunk - zs.avail_in;
    const size_t produced = out_chunk - zs.avail_out;
    in_pos += consumed;
    if (out_full && produced > 0) {
      return Status(ErrorCode::kCorrupt,
                    "deflate stream inflates past its declared size of " + std::to_string(out.size()),
                    static_cast<int64_t>(base_offset + in_pos));
    }
    out_pos += produced;
    if (rc == Z_STREAM_END) break;
    if (rc == Z_NEED_DICT || rc == Z_DATA_ERROR || rc == Z_MEM_ERROR || rc == Z_STREAM_ERROR) {
      std::string why = zs.msg ? zs.msg : "invalid deflate stream";
      return Status(ErrorCode::kCorrupt, "deflate: " + why,
                    static_cast<int64_t>(base_offset + in_pos));
    }
    if (consumed == 0 && produced == 0) {  // no progress: input exhausted inside the stream
      return Status(ErrorCode::kTruncated, "deflate stream ends early",
                    static_cast<int64_t>(base_offset + in_pos));
    }
  }
  V4D_RETURN_ERROR_IF(out_pos != out.size(), ErrorCode::kCorrupt,
                      "deflate stream inflates to " + std::to_string(out_pos) +
                          " bytes, declared " + std::to_string(out.size()),
                      static_cast<int64_t>(base_offset + in_pos));
  V4D_RETURN_ERROR_IF(in_pos != compressed.size(), ErrorCode::kCorrupt,
                      std::to_string(compressed.size() - in_pos) +
                          " trailing bytes after the deflate stream",
                      static_cast<int64_t>(base_offset + in_pos));
  return ok_status();
}

}  // namespace v4d
