// The two hand-assembled files every assembled vector starts from: small, valid, and touching
// what the reference encoders do not write (raw tables and payloads, octants placed by hand at
// every depth, a dense step, a non-zero background). Negative vectors change one thing of them.
#ifndef CONFORMANCE_BASE_FILES_H_
#define CONFORMANCE_BASE_FILES_H_

#include "conformance/assembler.h"

namespace conformance {

// 20×12×6 u8, blocks 8×8×4 (3×2×2 locations, partial at the far edges), five steps in GOVs of
// two: raw, deflate and deflate-delta tables; empty, homogeneous and voxel KeyBlocks (raw and
// predict-deflate); a KeyBlock released in the middle of its GOV and one used at two locations.
MvdFile base_mvd();
// 20×12×6 u8, roots of 8³ (3×2×1, clipped at x and y), leaves down to one voxel, background 7:
// a key frame with octants at every depth, a delta with a pseudo-empty node that splits a leaf
// and a replacement, an unchanged delta; a second GOV of a dense step then a delta.
DlloFile base_dllo();

// Block location b of base_mvd()'s grid, and the shape of its block.
inline constexpr uint32_t kBaseMvdLocations = 12;
v4d::Dims base_mvd_shape(uint32_t location);

}  // namespace conformance

#endif  // CONFORMANCE_BASE_FILES_H_
