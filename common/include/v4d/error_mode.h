// How an encoder bounds its error: the modes MVD and DLLO share (their values are written into
// both formats' headers: never renumber).
#ifndef V4D_ERROR_MODE_H_
#define V4D_ERROR_MODE_H_

#include <cstdint>

namespace v4d {

enum class ErrorMode : uint8_t {
  kLossless = 0,  // bit-exact
  kMaxAbs = 1,    // every decoded voxel within error_bound (stored units) of the input
  kNed = 2,       // every block (MVD) or octant (DLLO) within error_bound in the thesis's NED
};

// "lossless", "max-abs", "ned"
inline const char* error_mode_name(ErrorMode mode) {
  switch (mode) {
    case ErrorMode::kLossless: return "lossless";
    case ErrorMode::kMaxAbs: return "max-abs";
    case ErrorMode::kNed: return "ned";
  }
  return "invalid";
}

}  // namespace v4d

#endif  // V4D_ERROR_MODE_H_
