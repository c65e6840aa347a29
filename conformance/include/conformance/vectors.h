// The conformance vectors: how each is made. Positive vectors come from the reference encoders
// (phantoms at small sizes, every voxel type, mode and payload coding) and from the assembler
// (what the encoders never write); negative vectors are assembled files with one thing wrong and
// the error class a decoder must report. Everything here is deterministic: the generator writes
// these bytes, and a test checks that the checked-in vectors are exactly them.
#ifndef CONFORMANCE_VECTORS_H_
#define CONFORMANCE_VECTORS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "v4d/status.h"

namespace conformance {

// A reference image: spec/rendering.md's camera and a transfer function, one step.
struct ImageCase {
  uint32_t step = 0;
  std::string tf;  // a preset name (grey, ct-bone, mri-soft, vessels); its JSON ships beside the vectors
  uint32_t width = 64, height = 64;
  double azimuth = 30, elevation = 20;
  double perspective_fov = 0;  // 0: orthographic
  bool mip = false;
};

struct PositiveVector {
  std::string name;    // file stem, e.g. "mvd-heart-u8-deflate"
  std::string format;  // "mvd" or "dllo"
  std::string description;
  std::vector<uint8_t> bytes;
  // Lossless vectors made from an input: the SHA-256 of each input step, which decoding must give.
  std::vector<std::string> input_sha256;
  std::vector<ImageCase> images;
};

struct NegativeVector {
  std::string name;
  std::string format;
  std::string description;
  std::vector<uint8_t> bytes;
  bool strict = false;  // the decoder is asked to refuse a damaged footer or index (not to scan)
  uint32_t step = 0;    // opening the file and decoding this step must fail ...
  v4d::ErrorCode expect = v4d::ErrorCode::kCorrupt;  // ... with this class
  std::string field;    // the field the reference decoder names (informative)
};

std::vector<PositiveVector> positive_vectors();
std::vector<NegativeVector> negative_vectors();

// Features the positive vectors together must cover (names of conformance/features.h).
const std::vector<std::string>& required_features();

}  // namespace conformance

#endif  // CONFORMANCE_VECTORS_H_
