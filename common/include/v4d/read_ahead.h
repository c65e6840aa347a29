// A VolumeSequence that reads one step ahead on a thread of its own.
//
// While the caller works on step t (writes it to a file, renders it), step t + 1 of the inner
// sequence is already being decoded, so decoding and the caller's work overlap instead of adding
// up. It costs one extra volume of memory and changes nothing else: the same volumes in the same
// order, the same errors for the steps asked for. Random access works too; only sequential
// reads gain.
#ifndef V4D_READ_AHEAD_H_
#define V4D_READ_AHEAD_H_

#include <condition_variable>
#include <mutex>
#include <thread>

#include "v4d/volume_sequence.h"

namespace v4d {

class ReadAheadSequence final : public VolumeSequence {
 public:
  // `inner` must outlive this object and must not be used by anyone else meanwhile.
  explicit ReadAheadSequence(VolumeSequence& inner) : inner_(inner) {}
  ~ReadAheadSequence() override;
  ReadAheadSequence(const ReadAheadSequence&) = delete;
  ReadAheadSequence& operator=(const ReadAheadSequence&) = delete;

  const VolumeInfo& info() const override { return inner_.info(); }
  uint32_t step_count() const override { return inner_.step_count(); }
  Status read_step(uint32_t t, Volume& out) override;

 private:
  void start(uint32_t t);  // asks worker_ to read step t into next_
  void finish();           // waits for the read in flight, if any
  void work();

  VolumeSequence& inner_;
  // One worker for the object's life, so its thread-local decoder state (zstd contexts, scratch
  // buffers) is made once.
  std::thread worker_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool requested_ = false, done_ = false, stop_ = false;
  bool pending_ = false;  // a read was requested and not yet collected
  uint32_t pending_step_ = 0;
  Volume next_;
  Status next_status_;
};

}  // namespace v4d

#endif  // V4D_READ_AHEAD_H_
