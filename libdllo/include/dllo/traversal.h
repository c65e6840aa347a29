// Front-to-back orders of a DLLO's leaf octants, for renderers that composite octant by octant
// (thesis 3.3, table 3.1).
//
// Within a node, a child can hide another only if it lies nearer the eye along every axis where
// they differ; so visiting the children in the binary order of their numbers, after flipping the
// bits of the axes along which the view runs towards −axis, never visits a hidden child before
// the one hiding it. That gives one order per sign triple of the view direction: eight, four up
// to reversal (the reverse is the back-to-front order of the opposite direction), precomputed.
// Parallel projection uses one triple for every node. Perspective projection (an eye at a point)
// decides per node and axis: if the eye lies beyond the node's box along the axis, that side is
// in front for the node and everything in it (all nodes in one such region of the field of view
// share an order); if the eye's coordinate falls inside the box (the node straddles the eye's
// plane), the sign of the vector from the eye to the node's centre decides.
#ifndef DLLO_TRAVERSAL_H_
#define DLLO_TRAVERSAL_H_

#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "dllo/forest.h"
#include "dllo/llo.h"

namespace dllo {

// Bit a set: the view runs towards −a along axis a (0 x, 1 y, 2 z), so the high child is in front.
using AxisFlips = uint8_t;

// The child numbers (i + 2j + 4k, see child_of) of a node in front-to-back order for `flips`.
const std::array<uint8_t, 8>& child_order(AxisFlips flips);

// The flips of a view direction (from the eye into the scene), in voxel coordinates.
AxisFlips flips_of_direction(const std::array<double, 3>& direction);

struct View {
  bool perspective = false;
  std::array<double, 3> direction{0, 0, 1};  // parallel: the viewing direction
  std::array<double, 3> eye{0, 0, 0};        // perspective: the eye, in voxel coordinates (voxel
                                             // centres at integers)
};

// The leaves (a working tree's, by forest order) in front-to-back order for `view`: roots first
// by the same rule over the grid of roots, then recursively.
std::vector<const Leaf*> front_to_back(const Forest& forest, const std::map<uint64_t, Leaf>& leaves, const View& view);

}  // namespace dllo

#endif  // DLLO_TRAVERSAL_H_
