// The MVD encoder: cuts every volume into blocks, clusters the blocks of each group of volumes
// (GOV) into KeyBlocks within an error bound (thesis ch. 4, one-pass BIRCH-like clustering), and
// writes the file GOV by GOV (spec/mvd.md).
//
// Usage:
//   mvd::EncoderOptions options;
//   options.mode = mvd::ErrorMode::kMaxAbs;
//   options.error_bound = 8;  // stored units
//   mvd::EncodeStats stats;
//   V4D_RETURN_IF_ERROR(mvd::encode(sequence, "out.mvd", options, &stats));
#ifndef MVD_ENCODER_H_
#define MVD_ENCODER_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

#include "mvd/types.h"
#include "v4d/status.h"
#include "v4d/block_coding.h"
#include "v4d/thread_pool.h"
#include "v4d/volume_sequence.h"

namespace mvd {

struct EncoderOptions {
  ErrorMode mode = ErrorMode::kLossless;
  // kMaxAbs: the largest |decoded − input| of any voxel, in stored units (≥ 0; integer types use
  // its floor). kNed: the largest NED of any block. Ignored when lossless. (default 0)
  double error_bound = 0;
  // Block edge lengths in voxels, each 1..1024 (default 32×32×16: measured on the phantoms
  // against 8³, 16×16×8, 16³ and 32³ with zstd payloads, it gave the best or near-best ratio
  // lossless and at 1 %, and 10–50 % faster decoding than 16³; bench/mvd_tradeoff).
  v4d::Dims block{32, 32, 16};
  // Steps per group of volumes, ≥ 1: the seek granularity and the encoder's memory (default 8).
  uint32_t gov_length = 8;
  // kMaxAbs: the share of the bound given to quantizing KeyBlock voxels, 0..1; the rest bounds the
  // clustering. < 0 (default) = chosen per GOV: 0.5 when the blocks that differ from the block at
  // their location the step before typically lie within reach of the clustering, else 1
  // (noise-dominated data, or changes far larger than the bound, where only quantization pays;
  // blocks that stay the same share one KeyBlock either way).
  double quantizer_share = -1;
  // Entropy stage of KeyBlock payloads (default zstd level 3: as small as zlib -6 on the
  // phantoms, 3× faster to decode, 5× faster to encode). Deflate writes codings 1 and 2, which
  // every MVD 1.0 decoder reads; zstd writes codings 3 and 4 (MVD 1.1) and, for lossy modes on
  // integer voxels, 5 (MVD 1.2).
  v4d::EntropyOptions payload_entropy{v4d::EntropyCoder::kZstd, 3};
  // zlib level 1..9 of the Volume-KeyBlock tables (default 4).
  int deflate_level = 4;
  v4d::ThreadPool* pool = nullptr;   // nullptr = v4d::default_thread_pool(); not owned
  // Called after each step is read (steps done, steps total); may be empty.
  std::function<void(uint32_t, uint32_t)> progress;
};

struct EncodeStats {
  uint64_t input_bytes = 0;
  uint64_t output_bytes = 0;
  uint32_t govs = 0;
  uint64_t blocks = 0;                 // block locations × steps
  uint64_t empty_blocks = 0;           // all-zero blocks (no KeyBlock)
  uint64_t homogeneous_keyblocks = 0;  // stored as one value
  uint64_t voxel_keyblocks = 0;        // stored with a payload
  double max_abs_error = 0;            // achieved, over every voxel
  double max_ned = 0;                  // achieved, over every block
};

// Encodes `input` to `path` atomically. Deterministic: the same input and options give the same
// bytes, whatever the thread count.
v4d::Status encode(v4d::VolumeSequence& input, const std::filesystem::path& path,
                   const EncoderOptions& options, EncodeStats* stats = nullptr);
// The same, into memory.
v4d::Result<std::vector<uint8_t>> encode_to_memory(v4d::VolumeSequence& input,
                                                   const EncoderOptions& options,
                                                   EncodeStats* stats = nullptr);

}  // namespace mvd

#endif  // MVD_ENCODER_H_
