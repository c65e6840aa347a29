// Shared vocabulary of the MVD API.
#ifndef MVD_TYPES_H_
#define MVD_TYPES_H_

#include <cstdint>

#include "v4d/block_coding.h"
#include "v4d/error_mode.h"

namespace mvd {

// How the encoder bounds the error. Lossless: only identical blocks share a KeyBlock.
using ErrorMode = v4d::ErrorMode;
using v4d::error_mode_name;

}  // namespace mvd

#endif  // MVD_TYPES_H_
