#include "dllo/traversal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dllo/working_tree.h"
#include "v4d/phantom.h"

namespace dllo {
namespace {

TEST(Traversal, given_the_eight_sign_triples_expect_four_orders_and_their_reverses) {
  for (AxisFlips f = 0; f < 8; ++f) {
    std::array<uint8_t, 8> seen{};
    for (uint8_t c : child_order(f)) ++seen[c];
    EXPECT_EQ(seen, (std::array<uint8_t, 8>{1, 1, 1, 1, 1, 1, 1, 1}));
    auto reversed = child_order(f);
    std::reverse(reversed.begin(), reversed.end());
    EXPECT_EQ(reversed, child_order(static_cast<AxisFlips>(f ^ 7))) << "back to front is the opposite view";
  }
  EXPECT_EQ(flips_of_direction({1, -1, 0.5}), 2);
}

// A tree whose leaves are of many sizes: the LLO of a vessels phantom (merged background and
// homogeneous regions, 4³ voxel leaves), in a forest of several clipped roots.
struct Scene {
  Forest forest = std::move(Forest::make({45, 38, 29}, 4, 2)).value();
  WorkingTree tree{forest, v4d::VoxelType::kU16, 0};
  std::vector<int32_t> owner;  // per voxel, the leaf's position in a front-to-back order, or −1

  Scene() {
    v4d::PhantomOptions o;
    o.kind = v4d::PhantomKind::kVessels;
    o.dims = forest.dims();
    o.steps = 1;
    auto seq = std::move(v4d::read_all(**v4d::make_phantom(o))).value();
    BuildOptions b;
    b.max_error = 200;
    EXPECT_TRUE(tree.reset(std::move(build_llo(seq->step(0), forest, b)).value()).ok());
  }

  void rank(const std::vector<const Leaf*>& order) {
    const v4d::Dims d = forest.dims();
    owner.assign(d.voxel_count(), -1);
    for (size_t i = 0; i < order.size(); ++i) {
      const Box b = forest.box(order[i]->key);
      for (uint32_t z = 0; z < b.extent.z; ++z)
        for (uint32_t y = 0; y < b.extent.y; ++y)
          for (uint32_t x = 0; x < b.extent.x; ++x)
            owner[(uint64_t{b.origin.z + z} * d.y + b.origin.y + y) * d.x + b.origin.x + x] = static_cast<int32_t>(i);
    }
  }

  // Marches a ray; fails if it meets a leaf that comes earlier in the order than one it met
  // before (a hidden leaf composited before the one in front of it).
  void check_ray(std::array<double, 3> p, std::array<double, 3> dir) {
    const v4d::Dims d = forest.dims();
    int32_t last = -1;
    for (int s = 0; s < 4000; ++s, p[0] += dir[0] * 0.1, p[1] += dir[1] * 0.1, p[2] += dir[2] * 0.1) {
      const double x = std::round(p[0]), y = std::round(p[1]), z = std::round(p[2]);
      if (x < 0 || y < 0 || z < 0 || x >= d.x || y >= d.y || z >= d.z) continue;
      const int32_t o = owner[(static_cast<uint64_t>(z) * d.y + static_cast<uint64_t>(y)) * d.x + static_cast<uint64_t>(x)];
      if (o < 0) continue;
      ASSERT_GE(o, last) << "ray from (" << p[0] << "," << p[1] << "," << p[2] << ")";
      last = o;
    }
  }
};

std::array<double, 3> normalized(std::array<double, 3> v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / n, v[1] / n, v[2] / n};
}

TEST(Traversal, given_parallel_views_expect_no_leaf_before_one_that_hides_it) {
  Scene scene;
  ASSERT_GT(scene.tree.leaves().size(), 50u);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int v = 0; v < 12; ++v) {
    const auto dir = normalized({u(rng), u(rng), u(rng)});
    View view;
    view.direction = dir;
    const auto order = front_to_back(scene.forest, scene.tree.leaves(), view);
    ASSERT_EQ(order.size(), scene.tree.leaves().size()) << "every leaf once";
    scene.rank(order);
    for (int r = 0; r < 300; ++r) {
      // Start well outside the volume, behind the eye's side, aimed through a random point.
      const std::array<double, 3> target{(u(rng) + 1) * 22, (u(rng) + 1) * 19, (u(rng) + 1) * 14};
      scene.check_ray({target[0] - 150 * dir[0], target[1] - 150 * dir[1], target[2] - 150 * dir[2]}, dir);
      if (HasFatalFailure()) return;
    }
  }
}

TEST(Traversal, given_eyes_outside_and_inside_the_volume_expect_no_leaf_before_one_that_hides_it) {
  Scene scene;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::array<std::array<double, 3>, 4> eyes{{{-30, 10, 12}, {20, 17, 14}, {60, -20, 50}, {9.5, 30, -8}}};
  for (const auto& eye : eyes) {
    View view;
    view.perspective = true;
    view.eye = eye;
    const auto order = front_to_back(scene.forest, scene.tree.leaves(), view);
    ASSERT_EQ(order.size(), scene.tree.leaves().size());
    scene.rank(order);
    for (int r = 0; r < 400; ++r) {
      scene.check_ray(eye, normalized({u(rng), u(rng), u(rng)}));
      if (HasFatalFailure()) return;
    }
  }
}

}  // namespace
}  // namespace dllo
