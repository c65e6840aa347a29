#include "v4d/read_ahead.h"

#include <utility>

namespace v4d {

ReadAheadSequence::~ReadAheadSequence() {
  finish();
  if (worker_.joinable()) {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    worker_.join();
  }
}

void ReadAheadSequence::work() {
  std::unique_lock lock(mutex_);
  while (true) {
    changed_.wait(lock, [&] { return stop_ || requested_; });
    if (stop_) return;
    requested_ = false;
    const uint32_t t = pending_step_;
    lock.unlock();
    Status status = inner_.read_step(t, next_);
    lock.lock();
    next_status_ = std::move(status);
    done_ = true;
    changed_.notify_all();
  }
}

void ReadAheadSequence::finish() {
  if (!pending_) return;
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return done_; });
  pending_ = false;
}

void ReadAheadSequence::start(uint32_t t) {
  if (!worker_.joinable()) worker_ = std::thread([this] { work(); });
  {
    std::lock_guard lock(mutex_);
    pending_step_ = t;
    requested_ = true;
    done_ = false;
  }
  pending_ = true;
  changed_.notify_all();
}

Status ReadAheadSequence::read_step(uint32_t t, Volume& out) {
  const bool ready = pending_ && pending_step_ == t;
  finish();
  Status status;
  if (ready) {
    std::swap(out, next_);  // next_ keeps the caller's old buffer for the next read
    status = std::move(next_status_);
  } else {
    status = inner_.read_step(t, out);
  }
  if (status.ok() && t + 1 < inner_.step_count()) start(t + 1);
  return status;
}

}  // namespace v4d
