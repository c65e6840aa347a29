// The positive vectors: phantoms through the reference encoders with settings chosen so that
// together they reach every voxel type, mode, payload coding and structure of both specs, plus
// the two assembled files. Sizes are small (the whole set stays well under the 5 MB budget).
#include <stdexcept>

#include "base_files.h"
#include "conformance/sha256.h"
#include "conformance/vectors.h"
#include "dllo/encoder.h"
#include "mvd/encoder.h"
#include "v4d/phantom.h"

namespace conformance {
namespace {

using v4d::PhantomKind;
using v4d::VoxelType;

struct Input {
  PhantomKind kind;
  v4d::Dims dims;
  uint32_t steps;
  VoxelType type;
  double noise = -1;
  uint32_t period = 8;
};

std::unique_ptr<v4d::VolumeSequence> phantom(const Input& in) {
  v4d::PhantomOptions p;
  p.kind = in.kind;
  p.dims = in.dims;
  p.steps = in.steps;
  p.type = in.type;
  p.noise = in.noise;
  p.period_steps = in.period;
  auto seq = v4d::make_phantom(p);
  if (!seq.ok()) throw std::runtime_error("phantom: " + seq.status().to_string());
  return std::move(*seq);
}

std::vector<std::string> step_digests(v4d::VolumeSequence& seq) {
  std::vector<std::string> out;
  v4d::Volume volume;
  for (uint32_t t = 0; t < seq.step_count(); ++t) {
    if (!seq.read_step(t, volume).ok()) throw std::runtime_error("phantom step");
    out.push_back(sha256_hex(volume.bytes()));
  }
  return out;
}

template <class Result>
std::vector<uint8_t> bytes_or_throw(Result r, const std::string& name) {
  if (!r.ok()) throw std::runtime_error(name + ": " + r.status().to_string());
  return std::move(*r);
}

// A phantom through an encoder (`encode(sequence, options)`), on one thread: the bytes do not
// depend on the thread count, and one keeps generation simple.
template <class Options, class Encode>
PositiveVector encoded_vector(std::string name, std::string format, std::string description, const Input& in,
                              const Options& options, Encode encode) {
  v4d::ThreadPool pool(1);
  Options o = options;
  o.pool = &pool;
  auto seq = phantom(in);
  PositiveVector v;
  v.name = std::move(name);
  v.format = std::move(format);
  v.description = std::move(description);
  v.bytes = bytes_or_throw(encode(*seq, o), v.name);
  if (o.mode == v4d::ErrorMode::kLossless) v.input_sha256 = step_digests(*seq);
  return v;
}

PositiveVector mvd_vector(std::string name, std::string description, const Input& in,
                          const mvd::EncoderOptions& options) {
  return encoded_vector(std::move(name), "mvd", std::move(description), in, options,
                        [](v4d::VolumeSequence& s, const mvd::EncoderOptions& o) { return mvd::encode_to_memory(s, o); });
}

PositiveVector dllo_vector(std::string name, std::string description, const Input& in,
                           const dllo::EncoderOptions& options) {
  return encoded_vector(std::move(name), "dllo", std::move(description), in, options,
                        [](v4d::VolumeSequence& s, const dllo::EncoderOptions& o) { return dllo::encode_to_memory(s, o); });
}

const v4d::EntropyOptions kDeflate{v4d::EntropyCoder::kDeflate, 6};

// One 1024³ root over 1024×2×2 voxels: at depth d the node (1, 0, 0) covers x from 2^(10−d) to
// 2^(11−d), so nodes of depths 1..10 sit side by side in one key frame, and a one-voxel leaf at
// (0, 0, 0) ends the chain; a delta then replaces the whole root (depth 0). Every code length.
DlloFile code_key_file() {
  DlloFile f;
  f.info.dims = {1024, 2, 2};
  f.info.type = VoxelType::kU8;
  f.info.metadata = {{"conformance.vector", "dllo-code-keys"}};
  f.root_level = 10;
  f.min_leaf_level = 0;
  f.gov_length = 2;
  DlloStep key;
  key.kind = 0;
  DlloOctant first;
  first.code = octant_code(10, 0, 0, 0);
  first.kind = 2;
  first.payload = {42};  // raw coding: the voxel
  key.octants.push_back(first);
  for (uint32_t d = 10; d >= 1; --d) {
    DlloOctant o;
    o.code = octant_code(d, 1, 0, 0);
    o.kind = 1;
    o.value = 10.0 * d;
    o.mean = static_cast<float>(o.value);
    key.octants.push_back(o);
  }
  DlloStep whole;
  whole.kind = 1;
  DlloOctant root;
  root.code = 1;
  root.value = 5;
  root.mean = 5;
  whole.octants.push_back(root);
  f.govs = {{{key, whole}}};
  return f;
}

}  // namespace

std::vector<PositiveVector> positive_vectors() {
  std::vector<PositiveVector> out;
  {
    mvd::EncoderOptions o;
    o.block = {16, 16, 8};
    o.gov_length = 4;
    PositiveVector v = mvd_vector("mvd-vessels-u16-lossless",
                                  "vessels, lossless, zstd payloads, non-cubic partial blocks, two GOVs",
                                  {PhantomKind::kVessels, {40, 32, 20}, 6, VoxelType::kU16}, o);
    v.images = {{0, "vessels"}, {5, "vessels"}, {5, "vessels", 48, 40, 120, -35, 40, false}, {3, "grey", 64, 64, 0, 90, 0, true}};
    out.push_back(std::move(v));
  }
  {
    mvd::EncoderOptions o;
    o.block = {8, 8, 8};
    o.gov_length = 8;
    o.payload_entropy = kDeflate;
    o.deflate_level = 9;
    out.push_back(mvd_vector("mvd-heart-u8-deflate",
                             "periodic heart, u8, lossless, deflate payloads (MVD 1.0), one GOV, KeyBlocks reused across steps",
                             {PhantomKind::kHeart, {36, 28, 18}, 8, VoxelType::kU8, -1, 4}, o));
  }
  {
    mvd::EncoderOptions o;
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = 40;
    o.block = {16, 16, 8};
    o.gov_length = 3;
    out.push_back(mvd_vector("mvd-abdomen-i16-maxabs",
                             "noisy abdomen, i16, max-abs 40: prequantized-zstd payloads (MVD 1.2)",
                             {PhantomKind::kAbdomen, {32, 24, 12}, 5, VoxelType::kI16}, o));
  }
  {
    mvd::EncoderOptions o;
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = 0.01;
    o.block = {12, 10, 6};
    o.gov_length = 2;
    PositiveVector v = mvd_vector("mvd-heart-f32-maxabs-zstd", "heart, f32, max-abs 0.01: quantized-zstd payloads",
                                  {PhantomKind::kHeart, {30, 24, 14}, 4, VoxelType::kF32, -1, 2}, o);
    v.images = {{1, "mri-soft"}};
    out.push_back(std::move(v));
  }
  {
    mvd::EncoderOptions o;
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = 0.01;
    o.block = {12, 10, 6};
    o.gov_length = 4;
    o.payload_entropy = kDeflate;
    out.push_back(mvd_vector("mvd-heart-f32-maxabs-deflate", "heart, f32, max-abs 0.01: quantized (deflate) payloads",
                             {PhantomKind::kHeart, {30, 24, 14}, 4, VoxelType::kF32, -1, 2}, o));
  }
  {
    mvd::EncoderOptions o;
    o.mode = mvd::ErrorMode::kNed;
    o.error_bound = 0.5;
    o.block = {8, 8, 4};
    o.gov_length = 4;
    out.push_back(mvd_vector("mvd-vessels-u16-ned", "vessels, u16, NED 0.5 per block",
                             {PhantomKind::kVessels, {40, 32, 20}, 6, VoxelType::kU16}, o));
  }
  {
    mvd::EncoderOptions o;
    o.block = {8, 8, 5};
    o.gov_length = 2;
    out.push_back(mvd_vector("mvd-vessels-i32-lossless", "vessels, i32 (full scale 10^6), lossless: predict-zstd payloads (MVD 1.3)",
                             {PhantomKind::kVessels, {24, 20, 10}, 4, VoxelType::kI32}, o));
  }
  {
    mvd::EncoderOptions o;
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = 50000;
    o.block = {12, 10, 5};
    o.gov_length = 2;
    out.push_back(mvd_vector("mvd-heart-u32-maxabs",
                             "heart, u32 (full scale 4·10^9), max-abs 50000: prequantized-zstd payloads in 64-bit arithmetic (MVD 1.3)",
                             {PhantomKind::kHeart, {24, 20, 10}, 4, VoxelType::kU32, -1, 2}, o));
  }
  {
    mvd::EncoderOptions o;
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = 0.001;
    o.block = {10, 8, 4};
    o.gov_length = 2;
    out.push_back(mvd_vector("mvd-heart-f64-maxabs", "heart, f64, max-abs 0.001: quantized-zstd payloads with 8-byte escapes (MVD 1.3)",
                             {PhantomKind::kHeart, {20, 16, 8}, 4, VoxelType::kF64, -1, 2}, o));
  }
  {
    PositiveVector v;
    v.name = "mvd-assembled";
    v.format = "mvd";
    v.description = "hand-assembled u8: raw, deflate and deflate-delta tables; raw and predict-deflate KeyBlocks; "
                    "release in mid-GOV; oblique affine, scaling, metadata; a partial last GOV";
    v.bytes = assemble_mvd(base_mvd());
    out.push_back(std::move(v));
  }
  {
    dllo::EncoderOptions o;
    o.root_level = 4;
    o.min_leaf_level = 1;
    o.gov_length = 4;
    PositiveVector v = dllo_vector("dllo-vessels-u16-lossless",
                                   "vessels, u16, lossless: a clipped 3×2×2 forest of 16³ roots, leaves from 2³, two GOVs",
                                   {PhantomKind::kVessels, {40, 32, 20}, 6, VoxelType::kU16}, o);
    v.images = {{0, "vessels"}, {5, "vessels", 48, 40, 120, -35, 40, false}};
    out.push_back(std::move(v));
  }
  {
    dllo::EncoderOptions o;
    o.mode = v4d::ErrorMode::kMaxAbs;
    o.error_bound = 4;
    o.min_leaf_level = 2;
    o.gov_length = 8;
    o.payload_entropy = kDeflate;
    out.push_back(dllo_vector("dllo-heart-u8-maxabs-deflate", "periodic heart, u8, max-abs 4, deflate payloads, one GOV",
                              {PhantomKind::kHeart, {36, 28, 18}, 8, VoxelType::kU8, -1, 4}, o));
  }
  {
    dllo::EncoderOptions o;
    o.gov_length = 3;
    out.push_back(dllo_vector("dllo-abdomen-i16-lossless", "noisy abdomen, i16, lossless: dense steps where octants do not pay",
                              {PhantomKind::kAbdomen, {32, 24, 12}, 5, VoxelType::kI16}, o));
  }
  {
    dllo::EncoderOptions o;
    o.mode = v4d::ErrorMode::kNed;
    o.error_bound = 0.002;
    o.min_leaf_level = 2;
    o.gov_length = 2;
    o.background = 0;
    PositiveVector v = dllo_vector("dllo-heart-f32-ned", "heart, f32, NED 0.002 per octant",
                                   {PhantomKind::kHeart, {30, 24, 14}, 4, VoxelType::kF32, -1, 2}, o);
    v.images = {{2, "mri-soft"}};
    out.push_back(std::move(v));
  }
  {
    dllo::EncoderOptions o;
    o.root_level = 10;
    o.min_leaf_level = 0;
    o.gov_length = 4;
    out.push_back(dllo_vector("dllo-vessels-u8-deep",
                              "vessels, u8, lossless, one 1024³ root clipped to 12×10×6 and one-voxel leaves: code keys of every length up to 31 bits",
                              {PhantomKind::kVessels, {12, 10, 6}, 4, VoxelType::kU8, 0}, o));
  }
  {
    dllo::EncoderOptions o;
    o.mode = v4d::ErrorMode::kMaxAbs;
    o.error_bound = 500;
    o.min_leaf_level = 2;
    o.gov_length = 2;
    out.push_back(dllo_vector("dllo-abdomen-i32-maxabs", "noisy abdomen, i32 (full scale 10^6), max-abs 500 (DLLO 1.1)",
                              {PhantomKind::kAbdomen, {24, 20, 10}, 4, VoxelType::kI32}, o));
  }
  {
    dllo::EncoderOptions o;
    o.min_leaf_level = 1;
    o.gov_length = 2;
    out.push_back(dllo_vector("dllo-vessels-u32-lossless", "vessels, u32 (full scale 4·10^9), lossless (DLLO 1.1)",
                              {PhantomKind::kVessels, {24, 20, 10}, 4, VoxelType::kU32}, o));
  }
  {
    dllo::EncoderOptions o;
    o.min_leaf_level = 1;
    o.gov_length = 2;
    out.push_back(dllo_vector("dllo-heart-f64-lossless", "heart, f64, lossless (DLLO 1.1)",
                              {PhantomKind::kHeart, {20, 16, 8}, 4, VoxelType::kF64, -1, 2}, o));
  }
  {
    PositiveVector v;
    v.name = "dllo-assembled";
    v.format = "dllo";
    v.description = "hand-assembled u8, background 7: octants at every depth of 8³ roots, a pseudo-empty node that "
                    "splits a leaf, a replacement, an unchanged delta, a dense step, raw and predict-deflate voxels";
    v.bytes = assemble_dllo(base_dllo());
    out.push_back(std::move(v));
  }
  {
    PositiveVector v;
    v.name = "dllo-code-keys";
    v.format = "dllo";
    v.description = "hand-assembled: one 1024³ root over 1024×2×2, a leaf at every depth 0..10 (code keys of 1 to 31 bits, "
                    "varints of 1 to 5 bytes)";
    v.bytes = assemble_dllo(code_key_file());
    out.push_back(std::move(v));
  }
  return out;
}

const std::vector<std::string>& required_features() {
  static const std::vector<std::string> kRequired = {
      // both formats
      "voxel-type:u8", "voxel-type:u16", "voxel-type:i16", "voxel-type:f32", "voxel-type:i32", "voxel-type:u32",
      "voxel-type:f64", "mode:lossless", "mode:max-abs",
      "mode:ned", "govs:one", "govs:several", "gov:partial-last", "metadata", "scaling", "affine:oblique",
      "dims:anisotropic",
      // MVD
      "blocks:non-cubic", "blocks:partial-edge", "keyblock:empty", "keyblock:homogeneous", "keyblock:voxels",
      "keyblock:reused", "lvn:release-mid-gov", "table-coding:0", "table-coding:1", "table-coding:2",
      "version-minor:0", "version-minor:1", "version-minor:2", "version-minor:3",
      // block codings (MVD KeyBlocks and DLLO voxel octants)
      "coding:0", "coding:1", "coding:2", "coding:3", "coding:4", "coding:5",
      // DLLO
      "forest:several-roots", "forest:clipped-roots", "step:key-frame", "step:delta", "step:dense",
      "octant:pseudo-empty", "octant:homogeneous", "octant:voxels", "delta:crop", "delta:replace",
      "delta:unchanged", "background:non-zero", "code-depth:0", "code-depth:1", "code-depth:2", "code-depth:3",
      "code-depth:4", "code-depth:5", "code-depth:6", "code-depth:7", "code-depth:8", "code-depth:9",
      "code-depth:10", "code-bytes:1", "code-bytes:2", "code-bytes:3", "code-bytes:4", "code-bytes:5"};
  return kRequired;
}

}  // namespace conformance
