// Payload codings for the voxels of one block (an MVD KeyBlock or a DLLO octant), shared by both
// formats. Each coding has a stable numeric id written into files (spec/block_coding.md).
//
//   kRaw             voxels as stored, little-endian, x fastest.
//   kPredictDeflate  lossless: each voxel minus its Lorenzo prediction from its neighbours (modular
//                    integer arithmetic on the bit pattern, so f32 is lossless too), bytes shuffled
//                    into planes, deflated.
//   kQuantized       error-bounded: Lorenzo prediction from already *decoded* neighbours, the
//                    residual quantized uniformly so that every decoded voxel is within
//                    `max_error` (stored units) of the input, the codes deflated (after SZ).
//   kPredictZstd,    the same two, with a zstd frame in place of the zlib stream: as small or
//   kQuantizedZstd   smaller, and three times faster to decode.
//   kPrequantizedZstd  error-bounded, integer voxels: each voxel quantized on its own to a bin
//                    of width 2·max_error + 1, the bin numbers coded losslessly as differences
//                    along chosen axes, zstd; several times faster to decode than kQuantizedZstd
//                    (no voxel waits for its neighbours' decoded values). The encoder's default
//                    for integer voxels.
#ifndef V4D_BLOCK_CODING_H_
#define V4D_BLOCK_CODING_H_

#include <cstdint>
#include <span>
#include <vector>

#include "v4d/status.h"
#include "v4d/volume.h"

namespace v4d {

enum class BlockCoding : uint8_t {
  kRaw = 0,
  kPredictDeflate = 1,
  kQuantized = 2,
  kPredictZstd = 3,
  kQuantizedZstd = 4,
  kPrequantizedZstd = 5,
};
bool is_valid_block_coding(uint8_t raw);
// "raw", "predict-deflate", "quantized", "predict-zstd", "quantized-zstd", "prequantized-zstd"
const char* block_coding_name(BlockCoding coding);

// The entropy stage of the predictive codings, and its level: deflate 0..9, zstd 1..19; −1 is
// the coder's default (deflate 6, zstd 3).
enum class EntropyCoder : uint8_t { kDeflate, kZstd };
struct EntropyOptions {
  EntropyCoder coder = EntropyCoder::kZstd;
  int level = -1;
};

struct EncodedBlock {
  std::vector<uint8_t> payload;
  // The voxels a decoder will produce from `payload` (bit-exact with decode_block).
  std::vector<uint8_t> reconstruction;
};

// Encodes `voxels` (shape.voxel_count() voxels of `type`, x fastest). For kQuantized, every decoded
// voxel differs from the input by at most max_error (≥ 0; for integer types the effective bound is
// floor(max_error)); f32 input must be finite. Other codings ignore max_error.
// `level` is the entropy coder's (see EntropyOptions; −1 = its default).
Result<EncodedBlock> encode_block(BlockCoding coding, VoxelType type, Dims shape,
                                  std::span<const uint8_t> voxels, double max_error = 0,
                                  int level = -1);

// The coding a caller would want: the smallest (by an entropy estimate, compressing only the
// winner) of the lossless coding and, when max_error allows (≥ 1 for integer voxels, > 0 for
// finite f32), the quantized one, with the entropy coder asked for; raw when neither compresses.
struct AutoEncodedBlock {
  BlockCoding coding = BlockCoding::kRaw;
  EncodedBlock block;
};
Result<AutoEncodedBlock> encode_block_auto(VoxelType type, Dims shape, std::span<const uint8_t> voxels,
                                           double max_error, EntropyOptions entropy = {});

// The most bytes of voxels a payload of `payload_size` bytes can decode to in `coding` (deflate
// expands at most 1032:1, zstd 32768:1): decoders check a block's declared size against it
// before allocating.
uint64_t max_decoded_bytes(BlockCoding coding, uint64_t payload_size, VoxelType type);

// Decodes `payload` into `out` (exactly shape.voxel_count() · voxel_size(type) bytes). Validates
// everything; `base_offset` is the file offset of payload[0] for error messages.
Status decode_block(BlockCoding coding, VoxelType type, Dims shape,
                    std::span<const uint8_t> payload, std::span<uint8_t> out,
                    uint64_t base_offset = 0);

}  // namespace v4d

#endif  // V4D_BLOCK_CODING_H_
