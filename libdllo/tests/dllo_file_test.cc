// DLLO files end to end: encoder → bytes → reader, bounds, seeking, damage, hostile bytes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "dllo/encoder.h"
#include "dllo/reader.h"
#include "dllo/working_tree.h"
#include "v4d/byte_io.h"
#include "v4d/crc32.h"
#include "v4d/metrics.h"
#include "v4d/phantom.h"
#include "v4d/thread_pool.h"
#include "test_util.h"

namespace dllo {
namespace {

using v4d::Dims;
using v4d::ErrorCode;
using v4d::Volume;
using v4d::VoxelType;

std::unique_ptr<v4d::InMemorySequence> phantom(v4d::PhantomKind kind, VoxelType type, Dims dims, uint32_t steps,
                                               double noise = -1) {
  v4d::PhantomOptions o;
  o.kind = kind;
  o.type = type;
  o.dims = dims;
  o.steps = steps;
  o.noise = noise;
  return std::move(v4d::read_all(**v4d::make_phantom(o))).value();
}

EncoderOptions options_for(ErrorMode mode, double bound, uint32_t gov = 4) {
  EncoderOptions o;
  o.mode = mode;
  o.error_bound = bound;
  o.gov_length = gov;
  return o;
}

std::unique_ptr<Reader> open_bytes(std::vector<uint8_t> bytes, ReaderOptions options = {}) {
  auto r = Reader::open(v4d::make_memory_source(std::move(bytes)), options);
  EXPECT_TRUE(r.ok()) << r.status().to_string();
  return r.ok() ? std::move(r).value() : nullptr;
}

std::vector<Volume> decode_all(Reader& reader) {
  std::vector<Volume> out;
  for (uint32_t t = 0; t < reader.info().step_count; ++t) {
    auto frame = reader.next();
    if (!frame.ok()) {
      ADD_FAILURE() << "step " << t << ": " << frame.status().to_string();
      break;
    }
    Volume v;
    EXPECT_TRUE(reader.reconstruct(v).ok());
    out.push_back(std::move(v));
  }
  return out;
}

double max_error(const Volume& a, const Volume& b) { return v4d::compare_volumes(a, b)->max_abs_error; }

TEST(DlloFile, given_lossless_expect_every_step_bit_exact_for_every_type) {
  for (VoxelType type : v4d::kAllVoxelTypes) {
    auto seq = phantom(v4d::PhantomKind::kVessels, type, {37, 30, 19}, 6);
    EncodeStats stats;
    auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0), &stats);
    ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
    EXPECT_EQ(stats.max_abs_error, 0.0);
    auto reader = open_bytes(*bytes);
    ASSERT_TRUE(reader);
    EXPECT_TRUE(reader->info().volume == seq->info());
    EXPECT_EQ(reader->info().govs.size(), 2u);
    const auto decoded = decode_all(*reader);
    ASSERT_EQ(decoded.size(), 6u);
    for (uint32_t t = 0; t < 6; ++t) EXPECT_TRUE(decoded[t] == seq->step(t)) << voxel_type_name(type) << " step " << t;
  }
}

TEST(DlloFile, given_lossless_f32_with_nan_inf_and_signed_zeros_expect_the_same_bits) {
  const Dims dims{16, 16, 8};
  v4d::VolumeInfo info;
  info.dims = dims;
  info.type = VoxelType::kF32;
  std::vector<Volume> steps;
  for (uint32_t t = 0; t < 3; ++t) {
    Volume v(dims, VoxelType::kF32);
    auto x = v.voxels<float>();
    for (size_t i = 0; i < x.size(); ++i) {
      x[i] = i < 512 ? std::nanf("5") : i < 1024 ? -0.0f : i < 1536 ? INFINITY : float(i % 13) + t;
    }
    steps.push_back(std::move(v));
  }
  auto seq = v4d::InMemorySequence::create(info, steps);
  ASSERT_TRUE(seq.ok());
  auto bytes = encode_to_memory(**seq, options_for(ErrorMode::kLossless, 0));
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  auto reader = open_bytes(*bytes);
  const auto decoded = decode_all(*reader);
  ASSERT_EQ(decoded.size(), 3u);
  for (uint32_t t = 0; t < 3; ++t) {
    EXPECT_TRUE(std::equal(decoded[t].bytes().begin(), decoded[t].bytes().end(), steps[t].bytes().begin()))
        << "step " << t;
  }
}

TEST(DlloFile, given_max_abs_bound_expect_every_voxel_of_every_step_within_it) {
  for (VoxelType type : v4d::kAllVoxelTypes) {
    for (auto kind : {v4d::PhantomKind::kHeart, v4d::PhantomKind::kAbdomen}) {
      auto seq = phantom(kind, type, {40, 36, 18}, 7);
      const double bound = 0.01 * v4d::phantom_full_scale(type);
      EncodeStats stats;
      auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, bound, 3), &stats);
      ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
      const double effective = v4d::is_integer_voxel_type(type) ? std::floor(bound) : bound;
      EXPECT_LE(stats.max_abs_error, effective);
      auto reader = open_bytes(*bytes);
      const auto decoded = decode_all(*reader);
      ASSERT_EQ(decoded.size(), 7u);
      for (uint32_t t = 0; t < 7; ++t) {
        EXPECT_EQ(v4d::testing::voxels_beyond_bound(seq->step(t), decoded[t], effective), 0u)
            << voxel_type_name(type) << " step " << t;
      }
      auto lossless = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, 3));
      EXPECT_LT(bytes->size(), lossless->size()) << "a bound must buy a smaller file";
    }
  }
}

// spec/dllo.md §Error modes: in a lossy mode a NaN or infinite voxel decodes bit for bit, finite
// voxels within the bound; octants holding them are stored exactly and left alone while their
// bits stay the same.
TEST(DlloFile, given_non_finite_voxels_in_a_lossy_mode_expect_them_bit_for_bit_and_the_rest_within_the_bound) {
  auto seq = phantom(v4d::PhantomKind::kHeart, VoxelType::kF32, {40, 36, 18}, 6);
  std::vector<Volume> steps;
  for (uint32_t t = 0; t < seq->step_count(); ++t) steps.push_back(seq->step(t));
  steps = v4d::testing::with_non_finite_voxels(std::move(steps));
  auto with_nan = v4d::InMemorySequence::create(seq->info(), steps);
  ASSERT_TRUE(with_nan.ok());
  for (ErrorMode mode : {ErrorMode::kMaxAbs, ErrorMode::kNed}) {
    const double bound = 0.01 * v4d::phantom_full_scale(VoxelType::kF32);
    auto bytes = encode_to_memory(**with_nan, options_for(mode, bound, 3));
    ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
    auto reader = open_bytes(*bytes);
    v4d::testing::expect_non_finite_kept(steps, decode_all(*reader),
                                         mode == ErrorMode::kMaxAbs ? bound : std::numeric_limits<double>::infinity());
  }
  // f64 (max-abs: NED is refused for it), NaN payloads and infinities among values up to 1e300.
  const auto wide = v4d::testing::extreme_steps(VoxelType::kF64, {29, 23, 11}, 4, /*specials=*/true);
  v4d::VolumeInfo wide_info = seq->info();
  wide_info.dims = wide[0].dims();
  wide_info.type = VoxelType::kF64;
  auto wide_seq = v4d::InMemorySequence::create(wide_info, wide);
  ASSERT_TRUE(wide_seq.ok());
  auto bytes = encode_to_memory(**wide_seq, options_for(ErrorMode::kMaxAbs, 1, 3));
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  auto reader = open_bytes(*bytes);
  v4d::testing::expect_non_finite_kept(wide, decode_all(*reader), 1);
}

TEST(DlloFile, given_slow_ramp_expect_the_error_to_stay_bounded_over_100_steps) {
  // Every step rises by 0.4 of the bound: compared with the previous *input* (the thesis) every
  // change would be cropped and the error would grow without limit; against the decoded state
  // it stays within the bound.
  const Dims dims{24, 20, 10};
  const double bound = 10;
  std::vector<Volume> steps;
  for (uint32_t t = 0; t < 100; ++t) {
    Volume v(dims, VoxelType::kU16);
    auto x = v.voxels<uint16_t>();
    for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<uint16_t>(1000 + 4 * t + (i % 7));
    steps.push_back(std::move(v));
  }
  v4d::VolumeInfo info;
  info.dims = dims;
  info.type = VoxelType::kU16;
  auto ramp = v4d::InMemorySequence::create(info, steps);
  ASSERT_TRUE(ramp.ok());
  auto bytes = encode_to_memory(**ramp, options_for(ErrorMode::kMaxAbs, bound, 100));
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  auto reader = open_bytes(*bytes);
  const auto decoded = decode_all(*reader);
  ASSERT_EQ(decoded.size(), 100u);
  for (uint32_t t = 0; t < 100; ++t) ASSERT_LE(max_error(steps[t], decoded[t]), bound) << "step " << t;
}

TEST(DlloFile, given_anisotropic_noise_expect_lossless_file_within_one_percent_of_raw) {
  // Pure noise in a 256×256×12-like slab: nothing to merge, nothing to crop.
  auto seq = phantom(v4d::PhantomKind::kAbdomen, VoxelType::kU8, {96, 96, 12}, 3, 0.5);
  EncodeStats stats;
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0), &stats);
  ASSERT_TRUE(bytes.ok());
  const double raw = static_cast<double>(seq->info().volume_bytes()) * 3;
  const size_t fixed = 4096;  // file header, GOV header, index, footer, step record headers
  EXPECT_LE(static_cast<double>(bytes->size()), raw * 1.01 + fixed);
  auto reader = open_bytes(*bytes);
  const auto decoded = decode_all(*reader);
  ASSERT_EQ(decoded.size(), 3u);
  for (uint32_t t = 0; t < 3; ++t) EXPECT_TRUE(decoded[t] == seq->step(t));
}

TEST(DlloFile, given_coherent_data_expect_deltas_far_smaller_than_the_key_frame) {
  auto seq = phantom(v4d::PhantomKind::kHeart, VoxelType::kU16, {48, 48, 24}, 8, 0.0);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, 8));
  ASSERT_TRUE(bytes.ok());
  auto reader = open_bytes(*bytes);
  auto first = reader->next();
  ASSERT_TRUE(first.ok());
  EXPECT_EQ((*first)->kind, StepKind::kKeyFrame);
  const uint64_t key = (*first)->record_bytes;
  uint64_t deltas = 0;
  for (uint32_t t = 1; t < 8; ++t) {
    auto f = reader->next();
    ASSERT_TRUE(f.ok());
    EXPECT_EQ((*f)->kind, StepKind::kDelta);
    deltas += (*f)->record_bytes;
  }
  EXPECT_LT(deltas / 7, key / 2);
}

TEST(DlloFile, given_seek_expect_the_same_volumes_as_sequential_decoding) {
  auto seq = phantom(v4d::PhantomKind::kHeart, VoxelType::kU16, {30, 28, 16}, 11);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, 40, 4));
  ASSERT_TRUE(bytes.ok());
  auto reader = open_bytes(*bytes);
  const auto sequential = decode_all(*reader);
  ASSERT_EQ(sequential.size(), 11u);
  for (uint32_t t : {7u, 2u, 10u, 0u, 5u, 4u}) {
    ASSERT_TRUE(reader->seek(t).ok());
    auto f = reader->next();
    ASSERT_TRUE(f.ok());
    EXPECT_EQ((*f)->step, t);
    Volume v;
    ASSERT_TRUE(reader->reconstruct(v).ok());
    EXPECT_TRUE(v == sequential[t]) << "step " << t;
  }
}

// 12 steps of a textured box that moves across an empty background (the octants it leaves are
// removed, pseudo-empty), beside one that stays, and an octant that is textured and changing,
// then (from step 8) one value: a coarse leaf then covers the fine octants the step before
// changed.
std::unique_ptr<v4d::InMemorySequence> moving_boxes() {
  const Dims dims{48, 36, 20};
  v4d::VolumeInfo info;
  info.dims = dims;
  info.type = VoxelType::kU16;
  std::vector<Volume> steps;
  for (uint32_t t = 0; t < 12; ++t) {
    Volume v(dims, VoxelType::kU16);
    auto x = v.voxels<uint16_t>();
    for (uint32_t z = 2; z < 12; ++z)
      for (uint32_t y = 4; y < 14; ++y) {
        for (uint32_t i = 3 * t; i < 3 * t + 9; ++i) x[v.index(i, y, z)] = static_cast<uint16_t>(500 + 7 * i + 3 * y + z);
        for (uint32_t i = 36; i < 44; ++i) x[v.index(i, y + 18, z)] = static_cast<uint16_t>(900 + i * y);
      }
    for (uint32_t z = 8; z < 16; ++z)
      for (uint32_t y = 16; y < 24; ++y)
        for (uint32_t i = 16; i < 24; ++i) x[v.index(i, y, z)] = static_cast<uint16_t>(t >= 8 ? 1000 : 1000 + (i * y + z * t) % 97);
    steps.push_back(std::move(v));
  }
  auto seq = v4d::InMemorySequence::create(info, steps);
  return seq.ok() ? std::move(*seq) : nullptr;
}

// Reading on into a GOV, the leaves of its key frame that repeat the tree's (a coherent series,
// where the encoder codes the same voxels to the same bytes) are carried over, not decoded: the
// voxels are those of a reader that seeks there, `changed` covers every voxel that differs from
// the step before (and, `coherent`, lists less than the whole tree), and a reader that seeks
// there compares nothing.
void expect_key_frames_read_on_to_carried_over(v4d::VolumeSequence& seq, const EncoderOptions& options, bool coherent) {
  auto bytes = encode_to_memory(seq, options);
  ASSERT_TRUE(bytes.ok());
  auto reader = open_bytes(*bytes);
  auto seeking = open_bytes(*bytes);
  const uint32_t steps = seq.step_count(), gov = options.gov_length;
  Volume previous, v, w;
  uint32_t carried = 0;
  for (uint32_t t = 0; t < steps; ++t) {
    auto f = reader->next();
    ASSERT_TRUE(f.ok());
    ASSERT_TRUE(reader->reconstruct(v).ok());
    const bool read_on_key_frame = t > 0 && t % gov == 0;
    EXPECT_EQ((*f)->compared, read_on_key_frame) << "step " << t;
    if (read_on_key_frame) {
      carried += (*f)->carried;
      if (coherent) {
        EXPECT_LT((*f)->changed.size(), (*f)->leaves) << "step " << t;
      }
      ASSERT_TRUE(seeking->seek(t).ok());
      auto fresh = seeking->next();
      ASSERT_TRUE(fresh.ok());
      EXPECT_FALSE((*fresh)->compared);
      EXPECT_EQ((*fresh)->carried, 0u);
      ASSERT_TRUE(seeking->reconstruct(w).ok());
      EXPECT_TRUE(v == w) << "step " << t;
      std::vector<uint8_t> inside(v.voxel_count(), 0);
      for (const OctantKey& key : (*f)->changed) {
        const Box b = reader->forest().box(key);
        for (uint32_t z = b.origin.z; z < b.origin.z + b.extent.z; ++z)
          for (uint32_t y = b.origin.y; y < b.origin.y + b.extent.y; ++y)
            for (uint32_t x = b.origin.x; x < b.origin.x + b.extent.x; ++x) inside[v.index(x, y, z)] = 1;
      }
      for (uint64_t i = 0; i < v.voxel_count(); ++i) {
        if (!inside[i]) {
          ASSERT_EQ(v.value_at(i), previous.value_at(i)) << "step " << t << " voxel " << i;
        }
      }
    }
    previous = v;
  }
  if (coherent) {
    EXPECT_GT(carried, 0u);
  }
}

TEST(DlloFile, given_a_key_frame_read_on_to_expect_repeated_leaves_carried_over) {
  expect_key_frames_read_on_to_carried_over(*phantom(v4d::PhantomKind::kVessels, VoxelType::kU16, {64, 64, 32}, 12, 0.0),
                                            options_for(ErrorMode::kMaxAbs, 20, 4), true);
}

// The same where the key frame drops leaves of the step before (the moving box's old place),
// which must count as changed.
TEST(DlloFile, given_a_key_frame_read_on_to_that_drops_leaves_expect_them_listed_as_changed) {
  auto seq = moving_boxes();
  ASSERT_TRUE(seq);
  expect_key_frames_read_on_to_carried_over(*seq, options_for(ErrorMode::kLossless, 0, 6), false);
}

// Two volumes decoded into in turn, each holding the step before last, as a streaming renderer
// keeps them: within a chain of deltas, rewriting only the octants the last two steps changed
// gives reconstruct()'s bytes, and leaves every other voxel untouched.
TEST(DlloFile, given_a_volume_holding_the_step_before_last_expect_reconstruct_over_to_equal_reconstruct) {
  auto seq = moving_boxes();
  ASSERT_TRUE(seq);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, 6));
  ASSERT_TRUE(bytes.ok());
  const auto sequential = decode_all(*open_bytes(*bytes));
  ASSERT_EQ(sequential.size(), 12u);
  auto reader = open_bytes(*bytes);
  Volume held[2];
  std::vector<OctantKey> previous;
  bool previous_delta = false;
  uint32_t over = 0, removals = 0;
  for (uint32_t t = 0; t < 12; ++t) {
    auto f = reader->next();
    ASSERT_TRUE(f.ok());
    Volume& v = held[t % 2];
    const bool delta = (*f)->kind == StepKind::kDelta;
    if (t >= 2 && delta && previous_delta) {
      // In either order: this step's octants first or last (a leaf of this step may cover one of
      // the last step's from above, and it must still be painted over the background).
      std::vector<OctantKey> since = previous;
      since.insert(t % 2 ? since.end() : since.begin(), (*f)->changed.begin(), (*f)->changed.end());
      // Every voxel outside those octants is left as it was: a mark there stays.
      std::vector<uint8_t> inside(v.voxel_count(), 0);
      for (const OctantKey& key : since) {
        for_each_row(v.dims(), reader->forest().box(key), [&](uint64_t i) {
          std::fill_n(inside.begin() + static_cast<std::ptrdiff_t>(i), reader->forest().box(key).extent.x, 1);
          return true;
        });
      }
      const auto outside = std::find(inside.begin(), inside.end(), 0);
      ASSERT_NE(outside, inside.end());
      const size_t mark = static_cast<size_t>(outside - inside.begin());
      v.voxels<uint16_t>()[mark] = 7777;
      ASSERT_TRUE(reader->reconstruct_over(v, since).ok());
      EXPECT_EQ(v.voxels<uint16_t>()[mark], 7777) << "step " << t;
      v.voxels<uint16_t>()[mark] = sequential[t].voxels<uint16_t>()[mark];
      ++over;
      removals += (*f)->pseudo_empty;
    } else {
      ASSERT_TRUE(reader->reconstruct(v).ok());
    }
    EXPECT_TRUE(v == sequential[t]) << "step " << t;
    previous.assign((*f)->changed.begin(), (*f)->changed.end());
    previous_delta = delta;
  }
  EXPECT_GE(over, 4u);
  EXPECT_GT(removals, 0u);  // pseudo-empty octants were rewritten to the background
  // A volume of other dims, or a key outside the forest, is not taken for this file's.
  Volume other(Dims{4, 4, 4}, VoxelType::kU16);
  ASSERT_TRUE(reader->reconstruct_over(other, previous).ok());
  EXPECT_TRUE(other == sequential[11]);
  Volume again = sequential[0];
  const OctantKey outside_forest{1000, 0, 0, 0, 0};  // no such root
  ASSERT_TRUE(reader->reconstruct_over(again, std::span<const OctantKey>(&outside_forest, 1)).ok());
  EXPECT_TRUE(again == sequential[11]);
}

TEST(DlloFile, given_tiny_leaves_on_a_volume_near_the_limit_expect_the_tree_refused_not_a_memory_bomb) {
  auto seq = phantom(v4d::PhantomKind::kVessels, VoxelType::kU8, {64, 64, 32}, 1);
  EncoderOptions one_voxel_leaves = options_for(ErrorMode::kLossless, 0);
  one_voxel_leaves.min_leaf_level = 0;
  auto bytes = encode_to_memory(*seq, one_voxel_leaves);
  ASSERT_TRUE(bytes.ok());
  ReaderOptions tight;
  tight.max_volume_bytes = 64 * 64 * 32;  // the volume fits; 131072 one-voxel leaf positions do not
  auto refused = Reader::open(v4d::make_memory_source(*bytes), tight);
  EXPECT_EQ(refused.status().code(), ErrorCode::kLimitExceeded);
  EXPECT_EQ(refused.status().field(), "min_leaf_level");
  auto bigger = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0));  // 16³ leaves: 32 positions
  ASSERT_TRUE(bigger.ok());
  EXPECT_TRUE(Reader::open(v4d::make_memory_source(*bigger), tight).ok());
}

std::unique_ptr<v4d::InMemorySequence> sequence_of(std::vector<Volume> steps) {
  v4d::VolumeInfo info;
  info.dims = steps[0].dims();
  info.type = steps[0].type();
  info.metadata["source"] = "dllo test";
  return std::move(v4d::InMemorySequence::create(info, std::move(steps))).value();
}

const VoxelType kWideTypes[] = {VoxelType::kI32, VoxelType::kU32, VoxelType::kF64};

TEST(DlloWideTypes, given_extreme_i32_u32_f64_steps_expect_lossless_bit_exact_including_nan_payloads) {
  for (VoxelType type : kWideTypes) {
    auto seq = sequence_of(v4d::testing::extreme_steps(type, {29, 23, 11}, 5, /*specials=*/true));
    EncoderOptions o = options_for(ErrorMode::kLossless, 0, 3);
    o.min_leaf_level = 1;
    auto bytes = encode_to_memory(*seq, o);
    ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
    auto reader = open_bytes(*bytes);
    ASSERT_TRUE(reader);
    EXPECT_EQ(reader->info().version_minor, 1) << "voxel types 5..7 need DLLO 1.1";
    const auto decoded = decode_all(*reader);
    ASSERT_EQ(decoded.size(), 5u);
    for (uint32_t t = 0; t < 5; ++t) {
      EXPECT_TRUE(std::equal(decoded[t].bytes().begin(), decoded[t].bytes().end(), seq->step(t).bytes().begin()))
          << voxel_type_name(type) << " step " << t;
    }
  }
  auto old = phantom(v4d::PhantomKind::kHeart, VoxelType::kF32, {16, 16, 8}, 2);
  EXPECT_EQ(open_bytes(*encode_to_memory(*old, options_for(ErrorMode::kLossless, 0)))->info().version_minor, 0)
      << "files of types 1..4 stay DLLO 1.0";
}

TEST(DlloWideTypes, given_max_abs_on_extreme_steps_expect_every_voxel_of_every_step_within_it_exactly) {
  for (VoxelType type : kWideTypes) {
    for (double bound : {0.75, 1.0, 300.0, 70000.0, 3e9}) {
      auto seq = sequence_of(v4d::testing::extreme_steps(type, {29, 23, 11}, 5));
      EncoderOptions o = options_for(ErrorMode::kMaxAbs, bound, 3);
      o.min_leaf_level = 1;
      auto bytes = encode_to_memory(*seq, o);
      ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
      auto reader = open_bytes(*bytes);
      ASSERT_TRUE(reader);
      const auto decoded = decode_all(*reader);
      ASSERT_EQ(decoded.size(), 5u);
      const double effective = v4d::is_integer_voxel_type(type) ? std::floor(bound) : bound;
      for (uint32_t t = 0; t < 5; ++t) {
        EXPECT_EQ(v4d::testing::voxels_beyond_bound(seq->step(t), decoded[t], effective), 0u)
            << voxel_type_name(type) << " bound " << bound << " step " << t;
      }
    }
  }
}

TEST(DlloWideTypes, given_one_or_two_threads_expect_the_same_bytes_for_the_new_types) {
  for (VoxelType type : kWideTypes) {
    for (ErrorMode mode : {ErrorMode::kLossless, ErrorMode::kMaxAbs}) {
      auto seq = sequence_of(v4d::testing::extreme_steps(type, {40, 30, 12}, 4));
      v4d::ThreadPool one(1), two(2);
      EncoderOptions a = options_for(mode, 500), b = a;
      a.pool = &one;
      b.pool = &two;
      auto x = encode_to_memory(*seq, a), y = encode_to_memory(*seq, b);
      ASSERT_TRUE(x.ok() && y.ok());
      EXPECT_EQ(*x, *y) << voxel_type_name(type);
    }
  }
}

TEST(DlloWideTypes, given_ned_on_the_new_types_expect_refused_naming_the_type) {
  for (VoxelType type : kWideTypes) {
    auto seq = sequence_of(v4d::testing::extreme_steps(type, {8, 8, 4}, 2));
    auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kNed, 0.5));
    ASSERT_FALSE(bytes.ok());
    EXPECT_EQ(bytes.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(bytes.status().message().find(voxel_type_name(type)), std::string::npos) << bytes.status().message();
  }
}

TEST(DlloWideTypes, given_a_header_whose_voxel_type_is_changed_expect_errors_or_voxels_never_a_crash) {
  auto seq = sequence_of(v4d::testing::extreme_steps(VoxelType::kU32, {20, 16, 8}, 3));
  const auto bytes = std::move(encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, 1000, 2))).value();
  v4d::testing::expect_every_voxel_type_code_refused_or_read<Reader>(bytes);
}

TEST(DlloFile, given_one_or_two_threads_expect_the_same_bytes) {
  auto seq = phantom(v4d::PhantomKind::kAbdomen, VoxelType::kI16, {40, 30, 20}, 4);
  v4d::ThreadPool one(1), two(2);
  EncoderOptions a = options_for(ErrorMode::kMaxAbs, 20), b = a;
  a.pool = &one;
  b.pool = &two;
  auto x = encode_to_memory(*seq, a), y = encode_to_memory(*seq, b);
  ASSERT_TRUE(x.ok() && y.ok());
  EXPECT_EQ(*x, *y);
}

TEST(DlloFile, given_truncated_file_expect_every_complete_gov_to_decode) {
  auto seq = phantom(v4d::PhantomKind::kVessels, VoxelType::kU16, {32, 24, 16}, 9);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, 3));
  ASSERT_TRUE(bytes.ok());
  auto whole = open_bytes(*bytes);
  const auto govs = whole->info().govs;
  ASSERT_EQ(govs.size(), 3u);
  for (size_t g = 0; g < 3; ++g) {
    const uint64_t cut = govs[g].offset + govs[g].size + (g < 2 ? 7 : 0);  // just past GOV g
    std::vector<uint8_t> part(bytes->begin(), bytes->begin() + static_cast<ptrdiff_t>(cut));
    auto reader = open_bytes(part);
    ASSERT_TRUE(reader);
    EXPECT_TRUE(reader->info().index_rebuilt);
    ASSERT_EQ(reader->info().govs.size(), g + 1);
    for (uint32_t t = 0; t < 3 * (g + 1); ++t) {
      auto f = reader->next();
      ASSERT_TRUE(f.ok()) << f.status().to_string();
      Volume v;
      ASSERT_TRUE(reader->reconstruct(v).ok());
      EXPECT_TRUE(v == seq->step(t));
    }
    EXPECT_EQ(reader->next().status().code(), ErrorCode::kNotFound) << "later steps are missing, never invented";
  }
}

TEST(DlloFile, given_any_single_byte_damage_expect_an_error_or_intact_voxels_never_a_crash) {
  auto seq = phantom(v4d::PhantomKind::kHeart, VoxelType::kU8, {20, 18, 10}, 4);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, 3, 2));
  ASSERT_TRUE(bytes.ok());
  for (size_t i = 0; i < bytes->size(); i += 3) {
    auto damaged = *bytes;
    damaged[i] ^= 0x5A;
    auto reader = Reader::open(v4d::make_memory_source(damaged));
    if (!reader.ok()) continue;
    for (uint32_t t = 0; t < 4; ++t) {
      auto f = (*reader)->next();
      if (!f.ok()) {
        // A damaged GOV fails; the next may still decode.
        continue;
      }
      Volume v;
      ASSERT_TRUE((*reader)->reconstruct(v).ok());
      // CRCs cover every byte: a step that decodes is the encoder's.
      EXPECT_LE(max_error(seq->step((*f)->step), v), 3.0) << "byte " << i;
    }
  }
}

// Rewrites the first step record of the first GOV through `edit` (body bytes), fixing its CRC.
std::vector<uint8_t> edit_first_record(std::vector<uint8_t> bytes, const std::function<void(uint8_t* header)>& edit) {
  auto reader = open_bytes(bytes);
  const uint64_t rec = reader->info().govs[0].offset + 48;
  edit(bytes.data() + rec);
  uint64_t body_size = 0;
  std::memcpy(&body_size, bytes.data() + rec + 12, 8);
  uint32_t crc = v4d::crc32(std::span(bytes.data() + rec, 20));
  crc = v4d::crc32(std::span(bytes.data() + rec + 24, body_size), crc);
  std::memcpy(bytes.data() + rec + 20, &crc, 4);
  return bytes;
}

TEST(DlloFile, given_hostile_records_expect_corrupt_with_field_and_offset) {
  auto seq = phantom(v4d::PhantomKind::kVessels, VoxelType::kU16, {32, 24, 16}, 3);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, 3));
  ASSERT_TRUE(bytes.ok());
  // A dLLO where the GOV's key frame belongs.
  {
    auto bad = edit_first_record(*bytes, [](uint8_t* h) { h[4] = 1; });
    auto r = open_bytes(bad);
    auto f = r->next();
    ASSERT_FALSE(f.ok());
    EXPECT_EQ(f.status().field(), "step_kind");
    EXPECT_GE(f.status().byte_offset(), 0);
  }
  // An octant key outside the tree: the first record's key made a level deeper than the tree.
  {
    auto bad = edit_first_record(*bytes, [](uint8_t* h) {
      uint8_t* body = h + 24;
      body[1] = 0x7F;  // key code 127: depth 2 with digits ≠ 0 … or more than the tree allows
    });
    auto r = open_bytes(bad);
    auto f = r->next();
    EXPECT_FALSE(f.ok());
  }
  // Bad magic and an unknown major version.
  auto bad_magic = *bytes;
  bad_magic[1] = 'X';
  EXPECT_EQ(Reader::open(v4d::make_memory_source(bad_magic)).status().field(), "magic");
  auto major = *bytes;
  major[8] = 2;
  EXPECT_EQ(Reader::open(v4d::make_memory_source(major)).status().code(), ErrorCode::kUnsupported);
  // An MVD file is not a DLLO file.
  std::vector<uint8_t> mvd = {0x89, 'M', 'V', 'D', '\r', '\n', 0x1A, '\n'};
  mvd.resize(400);
  EXPECT_EQ(Reader::open(v4d::make_memory_source(mvd)).status().field(), "magic");
}

TEST(DlloFile, given_ned_bound_expect_every_leaf_octant_of_every_decoded_step_within_it) {
  for (VoxelType type : {VoxelType::kU8, VoxelType::kU16, VoxelType::kF32}) {
    for (auto kind : {v4d::PhantomKind::kHeart, v4d::PhantomKind::kVessels}) {
      auto seq = phantom(kind, type, {40, 36, 18}, 6);
      // The thesis's NED values (0.1-0.2) in stored units; f32 phantoms span 0..1.
      const double ned = type == VoxelType::kF32 ? 0.2 * v4d::phantom_full_scale(type) / 4095 : 0.2;
      EncodeStats stats;
      auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kNed, ned, 3), &stats);
      ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
      EXPECT_LE(stats.max_ned, ned);
      EXPECT_GT(stats.max_abs_error, 0.0) << "a NED bound is not lossless";
      auto reader = open_bytes(*bytes);
      EXPECT_EQ(reader->info().error_mode, ErrorMode::kNed);
      EXPECT_EQ(reader->info().error_bound, ned);
      const auto decoded = decode_all(*reader);
      ASSERT_EQ(decoded.size(), 6u);
      // The octants are those of each step's own octree, built from the input alone.
      const Forest& forest = reader->forest();
      BuildOptions build;
      build.ned = ned;
      for (uint32_t t = 0; t < 6; ++t) {
        auto llo = build_llo(seq->step(t), forest, build);
        ASSERT_TRUE(llo.ok());
        for (const Leaf& leaf : *llo) {
          ASSERT_LE(box_ned(decoded[t], seq->step(t), forest.box(leaf.key)), ned)
              << voxel_type_name(type) << " step " << t;
        }
      }
      auto lossless = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, 3));
      EXPECT_LT(bytes->size(), lossless->size());
    }
  }
}

// A tiny volume costs its raw bytes plus a fixed cost and its metadata entries (8 bytes each
// plus key and value), nothing that grows with a block or octree size it does not fill: the
// figures README.md states. The metadata here is what a NIfTI input carries.
TEST(DlloFile, given_1x1x1x1_and_2x2x2x1_volumes_expect_raw_bytes_plus_a_fixed_cost) {
  constexpr uint64_t kFixedCost = 388;
  for (const auto& tiny : v4d::testing::tiny_volume_cases()) {
    auto bytes = encode_to_memory(*tiny.sequence, EncoderOptions{});
    ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
    EXPECT_LE(bytes->size(), tiny.raw_bytes + tiny.metadata_bytes + kFixedCost) << tiny.name;
  }
}

}  // namespace
}  // namespace dllo
