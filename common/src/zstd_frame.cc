#include "v4d/zstd_frame.h"

#include <zstd.h>
#include <zstd_errors.h>

#include <memory>
#include <string>

namespace v4d {
namespace {

// Contexts are costly to create and reusable: one per thread, reset between uses.
struct ContextDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};
thread_local std::unique_ptr<ZSTD_CCtx, ContextDeleter> t_compress;
thread_local std::unique_ptr<ZSTD_DCtx, ContextDeleter> t_decompress;

// The largest window a frame may ask of the decoder: 2^27 (128 MiB) is zstd's own default cap
// and above any block payload.
constexpr int kMaxWindowLog = 27;

}  // namespace

Result<std::vector<uint8_t>> zstd_compress(std::span<const uint8_t> data, int level) {
  V4D_RETURN_ERROR_IF(level < 1 || level > 19, ErrorCode::kInvalidArgument,
                      "zstd level must be 1..19, got " + std::to_string(level));
  if (!t_compress) t_compress.reset(ZSTD_createCCtx());
  ZSTD_CCtx* c = t_compress.get();
  V4D_RETURN_ERROR_IF(c == nullptr, ErrorCode::kInternal, "ZSTD_createCCtx failed");
  ZSTD_CCtx_reset(c, ZSTD_reset_session_and_parameters);
  const bool ok = !ZSTD_isError(ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, level)) &&
                  !ZSTD_isError(ZSTD_CCtx_setParameter(c, ZSTD_c_contentSizeFlag, 1)) &&
                  !ZSTD_isError(ZSTD_CCtx_setParameter(c, ZSTD_c_checksumFlag, 0)) &&
                  !ZSTD_isError(ZSTD_CCtx_setParameter(c, ZSTD_c_dictIDFlag, 0));
  V4D_RETURN_ERROR_IF(!ok, ErrorCode::kInternal, "zstd rejected its parameters");
  std::vector<uint8_t> out(ZSTD_compressBound(data.size()));
  const size_t n = ZSTD_compress2(c, out.data(), out.size(), data.data(), data.size());
  V4D_RETURN_ERROR_IF(ZSTD_isError(n), ErrorCode::kInternal,
                      std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

Status zstd_decompress_exact(std::span<const uint8_t> compressed, std::span<uint8_t> out,
                             uint64_t base_offset) {
  const auto at = static_cast<int64_t>(base_offset);
  const size_t frame = ZSTD_findFrameCompressedSize(compressed.data(), compressed.size());
  if (ZSTD_isError(frame)) {
    // A frame whose header parses but whose blocks run past the input is cut short; anything
    // else is not a frame.
    const bool cut = ZSTD_getErrorCode(frame) == ZSTD_error_srcSize_wrong &&
                     ZSTD_getFrameContentSize(compressed.data(), compressed.size()) != ZSTD_CONTENTSIZE_ERROR;
    return Status(cut ? ErrorCode::kTruncated : ErrorCode::kCorrupt,
                  std::string("zstd frame: ") + ZSTD_getErrorName(frame), at, "zstd_frame");
  }
  V4D_RETURN_ERROR_IF(frame != compressed.size(), ErrorCode::kCorrupt,
                      std::to_string(compressed.size() - frame) + " bytes after the zstd frame",
                      at + static_cast<int64_t>(frame), "zstd_frame");
  const unsigned long long declared = ZSTD_getFrameContentSize(compressed.data(), compressed.size());
  V4D_RETURN_ERROR_IF(declared != out.size(), ErrorCode::kCorrupt,
                      declared == ZSTD_CONTENTSIZE_UNKNOWN
                          ? std::string("zstd frame does not declare its content size")
                          : "zstd frame declares " + std::to_string(declared) + " bytes, the block needs " +
                                std::to_string(out.size()),
                      at, "zstd_frame");
  if (!t_decompress) t_decompress.reset(ZSTD_createDCtx());
  ZSTD_DCtx* d = t_decompress.get();
  V4D_RETURN_ERROR_IF(d == nullptr, ErrorCode::kInternal, "ZSTD_createDCtx failed");
  ZSTD_DCtx_reset(d, ZSTD_reset_session_and_parameters);
  ZSTD_DCtx_setParameter(d, ZSTD_d_windowLogMax, kMaxWindowLog);
  const size_t n = ZSTD_decompressDCtx(d, out.data(), out.size(), compressed.data(), compressed.size());
  V4D_RETURN_ERROR_IF(ZSTD_isError(n), ErrorCode::kCorrupt,
                      std::string("zstd frame: ") + ZSTD_getErrorName(n), at, "zstd_frame");
  V4D_RETURN_ERROR_IF(n != out.size(), ErrorCode::kCorrupt,
                      "zstd frame holds " + std::to_string(n) + " bytes, the block needs " + std::to_string(out.size()),
                      at, "zstd_frame");
  return ok_status();
}

uint64_t zstd_max_expansion(uint64_t compressed_size) {
  constexpr uint64_t kBlockMax = 128 * 1024, kSlack = 1024;
  return compressed_size / 4 * kBlockMax + kBlockMax + kSlack;
}

}  // namespace v4d
