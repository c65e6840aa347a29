#include "prequantization.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace v4d::prequant {
namespace {

// integrate() undoes difference() along any set of axes, whatever the block's shape: rows of
// any length (the four-row transposed sums and the scalar rest), any number of rows, and values
// whose sums wrap.
TEST(Prequantization, IntegrateUndoesDifferenceForEveryShapeAndAxes) {
  std::mt19937 random(7);
  for (const Dims s : {Dims{1, 1, 1}, Dims{3, 1, 1}, Dims{4, 4, 1}, Dims{5, 3, 2}, Dims{8, 8, 8}, Dims{9, 7, 3}, Dims{32, 32, 16},
                       Dims{33, 5, 4}, Dims{2, 9, 1}, Dims{16, 3, 5}}) {
    const size_t n = size_t{s.x} * s.y * s.z;
    for (uint8_t axes = 0; axes <= kAllAxes; ++axes) {
      std::vector<uint32_t> m(n), r(n);
      for (uint32_t& v : m) v = static_cast<uint32_t>(random());
      difference(m.data(), s, axes, r.data());
      integrate(r.data(), s, axes);
      EXPECT_EQ(r, m) << s.x << "x" << s.y << "x" << s.z << " axes " << int(axes);
    }
  }
}

// Along x alone, each row's prefix sums, row by row.
TEST(Prequantization, IntegrateSumsEachRowAlongX) {
  const Dims s{6, 5, 1};
  std::vector<uint32_t> r(30);
  for (size_t i = 0; i < r.size(); ++i) r[i] = static_cast<uint32_t>(i % 7 + 1);
  std::vector<uint32_t> expected = r;
  for (size_t row = 0; row < 30; row += 6)
    for (size_t x = 1; x < 6; ++x) expected[row + x] += expected[row + x - 1];
  integrate(r.data(), s, kAxisX);
  EXPECT_EQ(r, expected);
}

}  // namespace
}  // namespace v4d::prequant
