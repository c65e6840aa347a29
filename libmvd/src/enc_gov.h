// Encoder internals: one GOV of input held block-major, its clustering into KeyBlocks, and its
// serialization into GOV bytes (spec/mvd.md §GOV).
#ifndef V4D_LIBMVD_SRC_ENC_GOV_H_
#define V4D_LIBMVD_SRC_ENC_GOV_H_

#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "format.h"
#include "mvd/encoder.h"
#include "v4d/gov_container.h"
#include "v4d/volume.h"

namespace mvd::enc {

// The steps of one GOV, each block's voxels contiguous (block-major), so that clustering and
// coding read blocks without strides.
class GovBlocks {
 public:
  GovBlocks(const format::BlockGrid& grid, v4d::VoxelType type);
  // Makes room for `steps` steps (uninitialized: every byte is written by add_step).
  void reserve(uint32_t steps) {
    if (steps <= capacity_) return;
    std::unique_ptr<uint8_t[]> grown(new uint8_t[uint64_t{steps} * step_bytes_]);
    if (steps_ > 0) std::memcpy(grown.get(), data_.get(), uint64_t{steps_} * step_bytes_);
    data_ = std::move(grown);
    capacity_ = steps;
  }
  // Appends a step (dims and type must match the grid).
  void add_step(const v4d::Volume& volume, v4d::ThreadPool& pool);
  void clear() { steps_ = 0; }

  uint32_t steps() const { return steps_; }
  const format::BlockGrid& grid() const { return grid_; }
  v4d::VoxelType type() const { return type_; }
  // Bytes of block b of step t.
  std::span<const uint8_t> block(uint32_t t, uint64_t b) const {
    const uint64_t begin = t * step_bytes_ + offsets_[b];
    return {data_.get() + begin, static_cast<size_t>(offsets_[b + 1] - offsets_[b])};
  }
  template <class T> std::span<const T> voxels(uint32_t t, uint64_t b) const {
    auto bytes = block(t, b);
    return {reinterpret_cast<const T*>(bytes.data()), bytes.size() / sizeof(T)};
  }

 private:
  format::BlockGrid grid_;
  v4d::VoxelType type_;
  std::vector<uint64_t> offsets_;  // byte offset of each block within a step, plus the end
  uint64_t step_bytes_ = 0;
  std::unique_ptr<uint8_t[]> data_;
  uint32_t capacity_ = 0;  // steps data_ can hold
  uint32_t steps_ = 0;
};

// Where a GOV's bytes go, in file order. The GOV header comes first as zeros, and patch_header
// overwrites it (the GOV's first kGovHeaderSize bytes) once its sizes are known.
struct GovResult {
  uint64_t size = 0;  // bytes written: the GOV header and step records
  uint32_t keyblock_count = 0;
  uint64_t empty_blocks = 0, homogeneous = 0, voxel_keyblocks = 0;
  double max_abs_error = 0, max_ned = 0;
  double quantizer_share = 0;  // the share used (kMaxAbs)
};

// Clusters and serializes one GOV whose first step is `first_step` as the next GOV of `out`.
v4d::Result<GovResult> encode_gov(const GovBlocks& gov, uint32_t first_step, const EncoderOptions& options,
                                  v4d::ThreadPool& pool, v4d::gov::Writer& out);

}  // namespace mvd::enc

#endif  // V4D_LIBMVD_SRC_ENC_GOV_H_
