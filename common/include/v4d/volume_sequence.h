// A source of time steps, read one at a time, so that no encoder needs a whole 4D series in memory.
#ifndef V4D_VOLUME_SEQUENCE_H_
#define V4D_VOLUME_SEQUENCE_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "v4d/status.h"
#include "v4d/volume.h"

namespace v4d {

// Usage:
//   Volume step;
//   for (uint32_t t = 0; t < seq.step_count(); ++t) {
//     V4D_RETURN_IF_ERROR(seq.read_step(t, step));
//     ... use step ...
//   }
class VolumeSequence {
 public:
  virtual ~VolumeSequence() = default;

  // Geometry shared by every step.
  virtual const VolumeInfo& info() const = 0;
  virtual uint32_t step_count() const = 0;
  // Fills `out` with step t (t < step_count()), reusing its storage when it is large enough.
  // Any order is allowed; sources backed by compressed streams are fastest in increasing order.
  virtual Status read_step(uint32_t t, Volume& out) = 0;
};

// Limits and policies for readers of untrusted sequence files (NIfTI, raw + JSON).
struct ReadOptions {
  // Largest single volume a reader will allocate, in bytes (0 = a quarter of physical memory).
  uint64_t max_volume_bytes = 0;
  // f32 data: false (default) = a NaN or infinite voxel is an error (kUnsupported) naming the step
  // and voxel; true = non-finite values are passed through bit-exactly.
  bool allow_non_finite = false;
};
// max_volume_bytes with 0 resolved to its default.
uint64_t effective_max_volume_bytes(const ReadOptions& options);

// The error a reader reports when a f32 volume holds a NaN/Inf and options forbid it; OK otherwise.
Status check_finite(const Volume& volume, uint32_t step, const ReadOptions& options);

// A sequence held in memory (tests, small tools). Owns its volumes.
class InMemorySequence final : public VolumeSequence {
 public:
  // Every volume must have info.dims and info.type (checked by create()).
  static Result<std::unique_ptr<InMemorySequence>> create(VolumeInfo info,
                                                          std::vector<Volume> steps);
  const VolumeInfo& info() const override { return info_; }
  uint32_t step_count() const override { return static_cast<uint32_t>(steps_.size()); }
  Status read_step(uint32_t t, Volume& out) override;
  const Volume& step(uint32_t t) const { return steps_.at(t); }

 private:
  InMemorySequence(VolumeInfo info, std::vector<Volume> steps)
      : info_(std::move(info)), steps_(std::move(steps)) {}
  VolumeInfo info_;
  std::vector<Volume> steps_;
};

// Reads every step of `source` into memory (tests and tools with small data only).
Result<std::unique_ptr<InMemorySequence>> read_all(VolumeSequence& source);

}  // namespace v4d

#endif  // V4D_VOLUME_SEQUENCE_H_
