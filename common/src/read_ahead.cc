#include "v4d/read_ahead.h"

#include <utility>

namespace v4d {

ReadAheadSequence::~ReadAheadSequence() { finish(); }

void ReadAheadSequence::finish() {
  if (pending_) {
    worker_.join();
    pending_ = false;
  }
}

void ReadAheadSequence::start(uint32_t t) {
  pending_ = true;
  pending_step_ = t;
  worker_ = std::thread([this, t] { next_status_ = inner_.read_step(t, next_); });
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
