#include "dllo/working_tree.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"
#include "v4d/metrics.h"

namespace dllo {
namespace {

using v4d::Dims;
using v4d::Volume;
using v4d::VoxelType;

std::vector<Volume> phantom_steps(v4d::PhantomKind kind, Dims dims, uint32_t steps, double noise = -1) {
  auto seq = v4d::testing::make_test_phantom(kind, dims, steps, noise);
  std::vector<Volume> out(steps);
  for (uint32_t t = 0; t < steps; ++t) EXPECT_TRUE(seq->read_step(t, out[t]).ok());
  return out;
}

// Runs the closed loop over `steps`: key frame, then one dLLO per step. Checks after every step
// that the decoder's working tree reproduces the encoder's view of it, and returns the error of
// each decoded step against its input and the number of changes per step.
struct LoopResult {
  std::vector<double> max_error;
  std::vector<size_t> changes, leaves;
};

LoopResult run_closed_loop(const std::vector<Volume>& steps, const Forest& f, const BuildOptions& o) {
  LoopResult run;
  WorkingTree encoder_state(f, steps[0].type(), o.background), decoder(f, steps[0].type(), o.background);
  Volume decoded;
  for (size_t t = 0; t < steps.size(); ++t) {
    auto llo = build_llo(steps[t], f, o);
    EXPECT_TRUE(llo.ok());
    run.leaves.push_back(llo->size());
    if (t == 0) {
      EXPECT_TRUE(encoder_state.reset(*llo).ok());
      EXPECT_TRUE(decoder.reset(*llo).ok());
      EXPECT_TRUE(encoder_state.reconstruct(decoded).ok());
      run.changes.push_back(llo->size());
    } else {
      auto changes = diff_llo(*llo, steps[t], o.max_error, encoder_state, decoded);
      EXPECT_TRUE(changes.ok()) << changes.status().to_string();
      for (const Change& c : *changes) EXPECT_TRUE(decoder.apply(c).ok());
      run.changes.push_back(changes->size());
    }
    Volume from_decoder;
    EXPECT_TRUE(decoder.reconstruct(from_decoder).ok());
    EXPECT_TRUE(from_decoder == decoded) << "the decoder holds what the encoder assumed, step " << t;
    run.max_error.push_back(v4d::compare_volumes(steps[t], from_decoder)->max_abs_error);
  }
  return run;
}

TEST(ClosedLoop, given_a_slow_ramp_expect_the_error_bounded_over_100_steps) {
  // Each step adds 1 to every voxel of a smooth field: below the bound of 4, so a step may be
  // cropped, but the drift must be caught before it exceeds the bound.
  const Dims dims{24, 20, 16};
  std::vector<Volume> steps(100, Volume(dims, VoxelType::kU16));
  for (uint32_t t = 0; t < steps.size(); ++t) {
    auto v = steps[t].voxels<uint16_t>();
    for (uint32_t z = 0, i = 0; z < dims.z; ++z)
      for (uint32_t y = 0; y < dims.y; ++y)
        for (uint32_t x = 0; x < dims.x; ++x, ++i) v[i] = static_cast<uint16_t>(500 + 10 * x + 3 * y + z + t);
  }
  auto f = Forest::make(dims, 3, 1);
  BuildOptions o;
  o.max_error = 4;
  const LoopResult run = run_closed_loop(steps, *f, o);
  size_t cropped_steps = 0;
  for (size_t t = 0; t < steps.size(); ++t) {
    EXPECT_LE(run.max_error[t], 4.0) << "step " << t;
    cropped_steps += t > 0 && run.changes[t] == 0;
  }
  EXPECT_GT(cropped_steps, 50u) << "steps within the bound of what the decoder holds cost nothing";
}

TEST(ClosedLoop, given_lossless_expect_every_step_bit_exact_and_unchanged_regions_cropped) {
  // Without noise, the vessels the bolus has not reached yet (or has left) do not change.
  const auto steps = phantom_steps(v4d::PhantomKind::kVessels, {48, 40, 24}, 6, 0.0);
  auto f = Forest::make(steps[0].dims(), 4, 1);
  const LoopResult run = run_closed_loop(steps, *f, {});
  for (size_t t = 0; t < steps.size(); ++t) EXPECT_EQ(run.max_error[t], 0.0) << "step " << t;
  for (size_t t = 1; t < steps.size(); ++t) EXPECT_LT(run.changes[t], run.leaves[t]) << "step " << t;
}

TEST(ClosedLoop, given_max_error_on_heart_expect_bound_held_on_every_step) {
  const auto steps = phantom_steps(v4d::PhantomKind::kHeart, {40, 40, 20}, 10);
  auto f = Forest::make(steps[0].dims(), 4, 1);
  BuildOptions o;
  o.max_error = 40;
  const LoopResult run = run_closed_loop(steps, *f, o);
  for (size_t t = 0; t < steps.size(); ++t) EXPECT_LE(run.max_error[t], 40.0) << "step " << t;
}

TEST(WorkingTree, given_hostile_changes_expect_errors) {
  auto f = Forest::make({8, 8, 8}, 3, 1);
  WorkingTree tree(*f, VoxelType::kU8, 0);
  Change outside;
  outside.key = {0, 1, 2, 0, 0};  // x beyond 2^1
  outside.pseudo_empty = true;
  EXPECT_EQ(tree.apply(outside).code(), v4d::ErrorCode::kCorrupt);
  Change shallow_voxels;
  shallow_voxels.key = {0, 1, 0, 0, 0};
  shallow_voxels.leaf.key = shallow_voxels.key;
  shallow_voxels.leaf.kind = LeafKind::kVoxels;
  shallow_voxels.leaf.voxels.assign(64, 1);
  EXPECT_EQ(tree.apply(shallow_voxels).code(), v4d::ErrorCode::kCorrupt) << "voxel leaves are at the minimum size";
  Change short_voxels;
  short_voxels.key = {0, 2, 0, 0, 0};
  short_voxels.leaf.key = short_voxels.key;
  short_voxels.leaf.kind = LeafKind::kVoxels;
  short_voxels.leaf.voxels.assign(7, 1);
  EXPECT_EQ(tree.apply(short_voxels).code(), v4d::ErrorCode::kCorrupt);
  Leaf parent, child;
  parent.key = {0, 1, 0, 0, 0};
  parent.value = 3;
  child.key = {0, 2, 1, 1, 1};
  child.value = 4;
  EXPECT_EQ(tree.reset({parent, child}).code(), v4d::ErrorCode::kCorrupt) << "overlapping octants";
}

// An 8³ volume's working tree that is one leaf of value 9, background 0.
WorkingTree one_leaf_tree() {
  auto f = Forest::make({8, 8, 8}, 3, 1);
  WorkingTree tree(*f, VoxelType::kU8, 0);
  Leaf root;
  root.key = {0, 0, 0, 0, 0};
  root.value = 9;
  EXPECT_TRUE(tree.reset({root}).ok());
  return tree;
}

TEST(WorkingTree, given_a_change_below_a_leaf_expect_the_leaf_split_around_it) {
  WorkingTree tree = one_leaf_tree();
  Change c;
  c.key = {0, 2, 3, 3, 3};
  c.pseudo_empty = true;
  ASSERT_TRUE(tree.apply(c).ok());
  Volume v;
  ASSERT_TRUE(tree.reconstruct(v).ok());
  auto s = v.voxels<uint8_t>();
  EXPECT_EQ(s[0], 9);
  EXPECT_EQ(s[(7 * 8 + 7) * 8 + 7], 0) << "the removed corner is background";
  EXPECT_EQ(s[(5 * 8 + 5) * 8 + 5], 9);
  EXPECT_EQ(tree.leaves().size(), 7u + 7u) << "root → 7 children + 7 grandchildren";
}

// The voxel leaves a change or a key frame removes leave their memory for new leaves
// (take_buffer): a reader decodes step after step into memory already faulted in.
TEST(WorkingTree, given_voxel_leaves_removed_expect_their_memory_taken_for_new_ones) {
  WorkingTree tree = one_leaf_tree();
  Change put;
  put.key = {0, 2, 0, 0, 0};
  put.leaf.key = put.key;
  put.leaf.kind = LeafKind::kVoxels;
  put.leaf.voxels = tree.take_buffer(8);  // nothing kept yet: new memory
  ASSERT_EQ(put.leaf.voxels.size(), 8u);
  std::fill(put.leaf.voxels.begin(), put.leaf.voxels.end(), uint8_t{7});
  const uint8_t* memory = put.leaf.voxels.data();
  ASSERT_TRUE(tree.apply(std::move(put)).ok());
  Change removal;  // the octant above it
  removal.key = {0, 1, 0, 0, 0};
  removal.pseudo_empty = true;
  ASSERT_TRUE(tree.apply(removal).ok());
  std::vector<uint8_t> again = tree.take_buffer(8);
  EXPECT_EQ(again.data(), memory);
  EXPECT_EQ(again.size(), 8u);
  EXPECT_NE(tree.take_buffer(8).data(), memory) << "taken once";

  Leaf leaf;
  leaf.key = {0, 2, 1, 0, 0};
  leaf.kind = LeafKind::kVoxels;
  leaf.voxels = std::move(again);
  std::vector<Leaf> key_frame;
  key_frame.push_back(std::move(leaf));
  ASSERT_TRUE(tree.reset(std::move(key_frame)).ok());
  ASSERT_TRUE(tree.reset({}).ok());  // a key frame removes every leaf
  std::vector<uint8_t> last = tree.take_buffer(8);
  EXPECT_EQ(last.data(), memory);

  // clear(), as a reader calls it before decoding a key frame, keeps the memory too.
  Leaf again_leaf;
  again_leaf.key = {0, 2, 1, 1, 0};
  again_leaf.kind = LeafKind::kVoxels;
  again_leaf.voxels = std::move(last);
  key_frame.clear();
  key_frame.push_back(std::move(again_leaf));
  ASSERT_TRUE(tree.reset(std::move(key_frame)).ok());
  tree.clear();
  EXPECT_TRUE(tree.leaves().empty());
  EXPECT_EQ(tree.take_buffer(8).data(), memory);
}

// reconstruct_over rewrites the changed nodes in any order: here a homogeneous leaf put at a
// node after a change below it covers that change's node from above, and rewriting the finer
// node last must not leave its background there.
TEST(WorkingTree, given_changes_in_either_order_expect_reconstruct_over_to_equal_reconstruct) {
  WorkingTree tree = one_leaf_tree();
  Volume held;
  ASSERT_TRUE(tree.reconstruct(held).ok());
  Change fine;  // a corner removed
  fine.key = {0, 2, 3, 3, 3};
  fine.pseudo_empty = true;
  Change coarse;  // then its whole octant one value
  coarse.key = {0, 1, 1, 1, 1};
  coarse.leaf.key = coarse.key;
  coarse.leaf.value = 5;
  ASSERT_TRUE(tree.apply(fine).ok());
  ASSERT_TRUE(tree.apply(coarse).ok());
  Volume expected;
  ASSERT_TRUE(tree.reconstruct(expected).ok());
  for (const auto& keys : {std::vector<OctantKey>{fine.key, coarse.key}, std::vector<OctantKey>{coarse.key, fine.key}}) {
    Volume v = held;
    tree.reconstruct_over(v, keys);
    EXPECT_TRUE(v == expected);
  }
}

}  // namespace
}  // namespace dllo
