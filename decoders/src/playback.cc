#include "render/playback.h"

#include <chrono>
#include <future>
#include <optional>

#include "v4d/thread_pool.h"

namespace render {
namespace {

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

v4d::Status play(BrickSource& source, Renderer& renderer, const RenderSettings& settings, uint32_t first, uint32_t count,
                 const FrameSink& sink, bool overlap_decoding) {
  if (count == 0) return v4d::Status();
  V4D_RETURN_IF_ERROR(source.seek(first));
  auto decode = [&source] { return source.next(); };
  // A decode beside a render stays on its own thread: had it taken the pool's workers first, the
  // render's parallel_for would run on one thread for all of its length (thread_pool.h).
  auto decode_beside = [&source] {
    v4d::SerialOnThisThread serial;
    return source.next();
  };
  std::future<v4d::Result<const BrickFrame*>> pending = std::async(std::launch::deferred, decode);
  // With look-ahead the second step is decoded before the first renders, and is then not
  // overlapped: the first frame cannot overlap the third step's decode, which would end its
  // validity (brick_source.h).
  std::optional<v4d::Result<const BrickFrame*>> ahead;
  const bool lookahead = count > 1 && renderer.wants_lookahead();
  v4d::ImageRgbaF scratch;  // for a renderer that keeps no image of its own (Renderer::render_view)
  for (uint32_t i = 0; i < count; ++i) {
    PlaybackTiming timing;
    auto start = std::chrono::steady_clock::now();
    v4d::Result<const BrickFrame*> frame = ahead ? std::move(*ahead) : pending.get();
    ahead.reset();
    if (frame.ok() && i == 0 && lookahead) {
      ahead = decode();
      if (ahead->ok()) renderer.expect_next(***ahead);
    }
    timing.decode_ms = ms_since(start);
    if (!frame.ok()) return frame.status();
    // The source keeps this frame valid through the next decode (brick_source.h).
    if (i + 1 < count && !ahead) {
      pending = overlap_decoding ? std::async(std::launch::async, decode_beside) : std::async(std::launch::deferred, decode);
    }
    start = std::chrono::steady_clock::now();
    auto rendered = renderer.render_view(**frame, settings, scratch);
    timing.render_ms = ms_since(start);
    if (!rendered.ok()) {
      if (pending.valid()) pending.wait();
      return rendered.status();
    }
    auto status = sink(**frame, **rendered, timing);
    if (!status.ok()) {
      if (pending.valid()) pending.wait();
      return status;
    }
  }
  return v4d::Status();
}

}  // namespace render
