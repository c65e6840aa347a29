// Shared vocabulary of the MVD API.
#ifndef MVD_TYPES_H_
#define MVD_TYPES_H_

#include <cstdint>

#include "v4d/block_coding.h"

namespace mvd {

// How the encoder bounds the error (values are written into files: never renumber).
enum class ErrorMode : uint8_t {
  kLossless = 0,  // bit-exact: only identical blocks share a KeyBlock
  kMaxAbs = 1,    // every decoded voxel within error_bound (stored units) of the input
  kNed = 2,       // every block within error_bound of the input in the thesis's NED
};
const char* error_mode_name(ErrorMode mode);  // "lossless", "max-abs", "ned"

}  // namespace mvd

#endif  // MVD_TYPES_H_
