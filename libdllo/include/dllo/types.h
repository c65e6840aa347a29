// Shared vocabulary of the DLLO API.
#ifndef DLLO_TYPES_H_
#define DLLO_TYPES_H_

#include "v4d/error_mode.h"

namespace dllo {

using ErrorMode = v4d::ErrorMode;
using v4d::error_mode_name;

}  // namespace dllo

#endif  // DLLO_TYPES_H_
