// The features a valid MVD or DLLO file exercises, found by walking its bytes with the offsets of
// spec/mvd.md and spec/dllo.md (not through libmvd or libdllo): what the manifests list and what
// the coverage check of the vector set adds up. Names are stable strings such as "coding:3",
// "table-coding:2", "lvn:release-mid-gov", "octant:pseudo-empty", "code-depth:4".
#ifndef CONFORMANCE_FEATURES_H_
#define CONFORMANCE_FEATURES_H_

#include <cstdint>
#include <set>
#include <span>
#include <string>

#include "v4d/status.h"

namespace conformance {

v4d::Result<std::set<std::string>> scan_features(std::span<const uint8_t> file);

}  // namespace conformance

#endif  // CONFORMANCE_FEATURES_H_
