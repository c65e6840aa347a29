#include "base_files.h"

#include <cmath>
#include <stdexcept>

#include "v4d/block_coding.h"

namespace conformance {
namespace {

constexpr uint32_t kE = 0xFFFFFFFF;  // empty block

v4d::VolumeInfo base_info(const char* name) {
  v4d::VolumeInfo info;
  info.dims = {20, 12, 6};
  info.type = v4d::VoxelType::kU8;
  info.spacing = {0.5, 0.75, 2.0};
  // Oblique: 30° about z, so a decoder that ignores off-diagonal terms shows it.
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  info.voxel_to_world = {{{0.5 * c, -0.75 * s, 0, -4}, {0.5 * s, 0.75 * c, 0, -4.5}, {0, 0, 2, -5}, {0, 0, 0, 1}}};
  info.time_step = 0.25;
  info.time_offset = 1.5;
  info.scale_slope = 0.5;
  info.scale_intercept = -3;
  info.metadata = {{"conformance.vector", name}, {"description", "hand-assembled"}};
  return info;
}

// Voxels 0, 1, 2, ... (mod 251) times `k`: a ramp with no run that a decoder could fake.
std::vector<uint8_t> ramp(const v4d::Dims& shape, uint32_t k) {
  std::vector<uint8_t> v(shape.voxel_count());
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<uint8_t>((i * k + 3) % 251);
  return v;
}

std::vector<uint8_t> coded(v4d::BlockCoding coding, const v4d::Dims& shape, const std::vector<uint8_t>& voxels) {
  auto block = v4d::encode_block(coding, v4d::VoxelType::kU8, shape, voxels, 0, 6);
  if (!block.ok()) throw std::runtime_error("encode_block: " + block.status().to_string());
  return block->payload;
}

MvdKeyBlock homogeneous(const v4d::Dims& shape, uint32_t lvn, double value) {
  MvdKeyBlock k;
  k.kind = 1;
  k.shape = shape;
  k.last_volume_number = lvn;
  k.value = value;
  return k;
}

MvdKeyBlock voxels(const v4d::Dims& shape, uint32_t lvn, v4d::BlockCoding coding, uint32_t k) {
  MvdKeyBlock b;
  b.kind = 2;
  b.coding = static_cast<uint8_t>(coding);
  b.shape = shape;
  b.last_volume_number = lvn;
  b.payload = coded(coding, shape, ramp(shape, k));
  return b;
}

DlloOctant leaf(uint32_t root, uint32_t depth, uint32_t x, uint32_t y, uint32_t z, double value) {
  DlloOctant o;
  o.root = root;
  o.code = octant_code(depth, x, y, z);
  o.kind = 1;
  o.value = value;
  o.mean = static_cast<float>(value);
  return o;
}

DlloOctant voxel(uint32_t root, uint32_t x, uint32_t y, uint32_t z, v4d::BlockCoding coding, uint8_t value) {
  DlloOctant o;
  o.root = root;
  o.code = octant_code(3, x, y, z);
  o.kind = 2;
  o.coding = static_cast<uint8_t>(coding);
  o.payload = coded(coding, {1, 1, 1}, {value});
  return o;
}

DlloOctant pseudo_empty(uint32_t root, uint32_t depth, uint32_t x, uint32_t y, uint32_t z) {
  DlloOctant o;
  o.root = root;
  o.code = octant_code(depth, x, y, z);
  o.kind = 0;
  return o;
}

}  // namespace

v4d::Dims base_mvd_shape(uint32_t b) {
  const uint32_t bx = b % 3, by = (b / 3) % 2, bz = b / 6;
  return {bx == 2 ? 4u : 8u, by == 1 ? 4u : 8u, bz == 1 ? 2u : 4u};
}

MvdFile base_mvd() {
  MvdFile f;
  f.info = base_info("mvd-assembled");
  f.block = {8, 8, 4};
  f.gov_length = 2;
  const auto shape = base_mvd_shape;
  // GOV 0. Step 0: KeyBlock 0 (homogeneous, released after step 0) at location 0, 1 (raw voxels)
  // at 1, 2 (homogeneous) at 11; the rest empty.
  MvdStep s0;
  s0.table_coding = 0;
  s0.table = {0, 1, kE, kE, kE, kE, kE, kE, kE, kE, kE, 2};
  s0.new_keyblocks = {homogeneous(shape(0), 0, 5), voxels(shape(1), 1, v4d::BlockCoding::kRaw, 7),
                      homogeneous(shape(11), 1, 200)};
  // Step 1: KeyBlock 1 at locations 0 and 1 (same shape), a new homogeneous 3 at 5.
  MvdStep s1;
  s1.table_coding = 2;
  s1.table = {1, 1, kE, kE, kE, 3, kE, kE, kE, kE, kE, 2};
  s1.new_keyblocks = {homogeneous(shape(5), 1, 9)};
  // GOV 1. Step 2: predict-deflate voxels at 4; step 3 the same table, raw.
  MvdStep s2;
  s2.table_coding = 1;
  s2.table = {kE, kE, kE, kE, 0, kE, kE, kE, kE, kE, 1, kE};
  s2.new_keyblocks = {voxels(shape(4), 3, v4d::BlockCoding::kPredictDeflate, 3), homogeneous(shape(10), 2, 255)};
  MvdStep s3;
  s3.table_coding = 0;
  s3.table = {kE, kE, kE, kE, 0, kE, kE, kE, kE, kE, kE, kE};
  // GOV 2, partial: one all-empty step.
  MvdStep s4;
  s4.table_coding = 1;
  s4.table.assign(kBaseMvdLocations, kE);
  f.govs = {{{s0, s1}}, {{s2, s3}}, {{s4}}};
  return f;
}

DlloFile base_dllo() {
  using v4d::BlockCoding;
  DlloFile f;
  f.info = base_info("dllo-assembled");
  f.root_level = 3;
  f.min_leaf_level = 0;
  f.gov_length = 3;
  f.background = 7;
  f.variance_threshold = 0;
  // Roots (8³, grid 3×2×1): 0 at x 0..7, 1 at 8..15, 2 at 16..19 (clipped), 3..5 at y 8..11.
  DlloStep key;
  key.kind = 0;
  key.octants = {
      leaf(0, 0, 0, 0, 0, 10),                        // depth 0: the whole root
      leaf(1, 1, 0, 0, 0, 20),                        // depth 1: (8..11, 0..3, 0..3)
      leaf(1, 2, 2, 2, 2, 33),                        // depth 2: (12..13, 4..5, 4..5)
      voxel(1, 7, 7, 5, BlockCoding::kRaw, 77),       // depth 3: one voxel at (15, 7, 5)
      voxel(2, 0, 0, 0, BlockCoding::kRaw, 90),       // the clipped root's first voxel
      leaf(2, 1, 0, 1, 0, 60),                        // (16..19 of 16..23, 4..7, 0..3)
      leaf(4, 0, 0, 0, 0, 50),                        // a root clipped in y: (8..15, 8..11, 0..5)
  };
  // A delta: a pseudo-empty node inside root 0's leaf (split, one child's region removed), a
  // replacement of root 4.
  DlloStep delta;
  delta.kind = 1;
  delta.octants = {pseudo_empty(0, 1, 1, 1, 0), leaf(4, 0, 0, 0, 0, 51)};
  DlloStep unchanged;
  unchanged.kind = 1;
  // GOV 1: a dense step, then a delta that empties root 0 and sets a voxel of root 5.
  DlloStep dense;
  dense.kind = 2;
  dense.dense.resize(f.info.dims.voxel_count());
  for (size_t i = 0; i < dense.dense.size(); ++i) dense.dense[i] = static_cast<uint8_t>((i * 37) % 256);
  DlloStep after_dense;
  after_dense.kind = 1;
  after_dense.octants = {pseudo_empty(0, 0, 0, 0, 0), voxel(5, 3, 3, 5, BlockCoding::kPredictDeflate, 123)};
  f.govs = {{{key, delta, unchanged}}, {{dense, after_dense}}};
  return f;
}

}  // namespace conformance
