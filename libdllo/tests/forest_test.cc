#include "dllo/forest.h"

#include <gtest/gtest.h>

#include <set>

namespace dllo {
namespace {

TEST(Forest, given_anisotropic_dims_expect_clipped_roots_not_a_padded_cube) {
  auto f = Forest::make({256, 256, 12}, 4, 1);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->root_grid(), (v4d::Dims{16, 16, 1}));
  EXPECT_EQ(f->max_depth(), 3);
  const Box b = f->box({17, 0, 0, 0, 0});  // second row of roots, first column
  EXPECT_EQ(b.origin, (v4d::Dims{16, 16, 0}));
  EXPECT_EQ(b.extent, (v4d::Dims{16, 16, 12}));
  // The children of a root below z = 12 exist; a depth-2 node at z = 12 does not.
  EXPECT_TRUE(f->contains({0, 2, 3, 3, 2}));  // z origin 8
  EXPECT_FALSE(f->contains({0, 2, 0, 0, 3}));  // z origin 12: outside
  EXPECT_EQ(f->box({0, 2, 0, 0, 2}).extent, (v4d::Dims{4, 4, 4}));
  EXPECT_EQ(f->box({0, 3, 0, 0, 5}).extent, (v4d::Dims{2, 2, 2}));
}

TEST(Forest, given_keys_expect_children_inside_their_parent_order_range) {
  auto f = Forest::make({40, 24, 20}, 4, 1);
  ASSERT_TRUE(f.ok());
  std::set<uint64_t> seen;
  for (uint32_t x = 0; x < 8; ++x) {
    for (uint32_t y = 0; y < 8; ++y) {
      for (uint32_t z = 0; z < 8; ++z) {
        const OctantKey k{1, 3, x, y, z};
        if (!f->contains(k)) continue;
        const OctantKey parent{1, 2, x / 2, y / 2, z / 2};
        const uint64_t po = f->order(parent);
        EXPECT_GE(f->order(k), po);
        EXPECT_LT(f->order(k), po + f->span(2));
        EXPECT_TRUE(seen.insert(f->order(k)).second);
      }
    }
  }
  EXPECT_LT(f->order({0, 0, 0, 0, 0}) + f->span(0), f->order({1, 0, 0, 0, 0}) + 1);
}

TEST(Forest, given_bad_levels_or_keys_expect_rejected) {
  EXPECT_FALSE(Forest::make({4, 4, 4}, 11, 0).ok());
  EXPECT_FALSE(Forest::make({4, 4, 4}, 2, 3).ok());
  EXPECT_FALSE(Forest::make({0, 4, 4}, 2, 0).ok());
  auto f = Forest::make({4, 4, 4}, 2, 0);
  ASSERT_TRUE(f.ok());
  EXPECT_FALSE(f->contains({1, 0, 0, 0, 0}));  // one root only
  EXPECT_FALSE(f->contains({0, 3, 0, 0, 0}));  // deeper than the minimum leaf
  EXPECT_FALSE(f->contains({0, 1, 2, 0, 0}));  // coordinate beyond 2^depth
}

}  // namespace
}  // namespace dllo
