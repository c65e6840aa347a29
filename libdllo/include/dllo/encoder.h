// DLLO encoder: a 4D sequence → a DLLO file (spec/dllo.md), GOV by GOV.
//
// Each GOV starts with a key frame, the linear level octree of its first step; every later step
// is a dLLO against what the decoder will hold (closed loop, dllo/working_tree.h), so the error of
// every decoded voxel of every step stays within the bound and never accumulates. Voxel octants
// are coded with the block codings MVD uses (spec/block_coding.md); their decoded voxels, not the
// input's, are what later steps are compared with. The encoder holds the input step, the decoded
// step and the working tree.
#ifndef DLLO_ENCODER_H_
#define DLLO_ENCODER_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <vector>

#include "dllo/types.h"
#include "v4d/block_coding.h"
#include "v4d/status.h"
#include "v4d/thread_pool.h"
#include "v4d/volume_sequence.h"

namespace dllo {

struct EncoderOptions {
  ErrorMode mode = ErrorMode::kLossless;
  // kMaxAbs: stored units, ≥ 0 (integer types: its floor). kNed: every leaf octant of every
  // decoded step has sqrt(Σ (decoded − input)²) / n ≤ error_bound over its n voxels.
  double error_bound = 0;
  uint8_t min_leaf_level = 4;             // leaves are at least 2^l voxels on a side (16³: measured best)
  uint8_t root_level = 0;                 // roots of 2^level (0: the smallest covering the largest dim, ≤ 10)
  double variance_threshold = std::numeric_limits<double>::infinity();  // ν (thesis); inf: the bound decides
  double background = 0;                  // a voxel value: octants of exactly it are white, not stored
  uint32_t gov_length = 8;                // steps per GOV (seek granularity)
  v4d::EntropyOptions payload_entropy{v4d::EntropyCoder::kZstd, 3};
  v4d::ThreadPool* pool = nullptr;  // nullptr = v4d::default_thread_pool(); not owned
  std::function<void(uint32_t done, uint32_t total)> progress;
};

struct EncodeStats {
  uint64_t input_bytes = 0, output_bytes = 0;
  uint32_t govs = 0;
  uint64_t key_frame_octants = 0, delta_octants = 0, pseudo_empty = 0, dense_steps = 0;
  double max_abs_error = 0;  // measured on the decoded values
  double max_ned = 0;        // kNed: the largest NED of a leaf octant of any step, decoded
};

// Writes atomically (a temporary file renamed on success).
v4d::Status encode(v4d::VolumeSequence& input, const std::filesystem::path& path, const EncoderOptions& options,
                   EncodeStats* stats = nullptr);
v4d::Result<std::vector<uint8_t>> encode_to_memory(v4d::VolumeSequence& input, const EncoderOptions& options,
                                                   EncodeStats* stats = nullptr);

}  // namespace dllo

#endif  // DLLO_ENCODER_H_
