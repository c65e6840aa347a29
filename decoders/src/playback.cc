#include "render/playback.h"

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include "v4d/thread_pool.h"

namespace render {
namespace {

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The thread that decodes each next step beside the render of the current one, one thread for
// the whole playback: once it has handed a step over it goes on with what it can do of the step
// after (BrickSource::prefetch) while the render runs, and a request waits for that to end, so
// that the source is only ever used by one thread at a time.
class DecodeThread {
 public:
  explicit DecodeThread(BrickSource& source) : source_(source), thread_([this] { run(); }) {}
  // Lets a decode under way finish (its frame is dropped).
  ~DecodeThread() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  DecodeThread(const DecodeThread&) = delete;
  DecodeThread& operator=(const DecodeThread&) = delete;

  // Starts decoding the next step; take() returns it.
  void start() {
    {
      std::lock_guard lock(mutex_);
      requested_ = true;
    }
    wake_.notify_all();
  }
  v4d::Result<const BrickFrame*> take() {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [&] { return result_.has_value(); });
    v4d::Result<const BrickFrame*> frame = std::move(*result_);
    result_.reset();
    return frame;
  }

 private:
  void run() {
    // Its decodes stay on this thread: had one taken the pool's workers first, the render's
    // parallel_for would run on one thread for all of its length (thread_pool.h).
    v4d::SerialOnThisThread serial;
    std::unique_lock lock(mutex_);
    while (true) {
      wake_.wait(lock, [&] { return requested_ || stop_; });
      if (!requested_) return;
      requested_ = false;
      lock.unlock();
      v4d::Result<const BrickFrame*> frame = source_.next();
      const bool go_on = frame.ok();
      lock.lock();
      result_ = std::move(frame);
      wake_.notify_all();
      if (go_on && !stop_) {
        lock.unlock();
        source_.prefetch();
        lock.lock();
      }
    }
  }

  BrickSource& source_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool requested_ = false, stop_ = false;
  std::optional<v4d::Result<const BrickFrame*>> result_;
  std::thread thread_;  // last: it starts once the members above exist
};

}  // namespace

v4d::Status play(BrickSource& source, Renderer& renderer, const RenderSettings& settings, uint32_t first, uint32_t count,
                 const FrameSink& sink, bool overlap_decoding) {
  if (count == 0) return v4d::Status();
  V4D_RETURN_IF_ERROR(source.seek(first));
  std::optional<DecodeThread> beside;
  if (overlap_decoding && count > 1) beside.emplace(source);
  bool pending = false;  // the next step is being decoded beside
  // With look-ahead the second step is decoded before the first renders, and is then not
  // overlapped: the first frame cannot overlap the third step's decode, which would end its
  // validity (brick_source.h).
  std::optional<v4d::Result<const BrickFrame*>> ahead;
  const bool lookahead = count > 1 && renderer.wants_lookahead();
  v4d::ImageRgbaF scratch;  // for a renderer that keeps no image of its own (Renderer::render_view)
  for (uint32_t i = 0; i < count; ++i) {
    PlaybackTiming timing;
    auto start = std::chrono::steady_clock::now();
    v4d::Result<const BrickFrame*> frame = ahead ? std::move(*ahead) : pending ? beside->take() : source.next();
    ahead.reset();
    pending = false;
    if (frame.ok() && i == 0 && lookahead) {
      ahead = source.next();
      if (ahead->ok()) renderer.expect_next(***ahead);
    }
    timing.decode_ms = ms_since(start);
    if (!frame.ok()) return frame.status();
    // The source keeps this frame valid through the next decode (brick_source.h).
    if (i + 1 < count && !ahead && beside) {
      beside->start();
      pending = true;
    }
    start = std::chrono::steady_clock::now();
    auto rendered = renderer.render_view(**frame, settings, scratch);
    timing.render_ms = ms_since(start);
    if (!rendered.ok()) return rendered.status();  // ~DecodeThread lets a decode under way finish
    auto status = sink(**frame, **rendered, timing);
    if (!status.ok()) return status;
  }
  return v4d::Status();
}

}  // namespace render
