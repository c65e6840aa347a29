#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>

#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "v4d/byte_source.h"
#include "v4d/crc32.h"
#include "v4d/metrics.h"
#include "v4d/phantom.h"
#include "test_util.h"

namespace mvd {
namespace {

using v4d::Dims;
using v4d::ErrorCode;
using v4d::Status;
using v4d::Volume;
using v4d::VoxelType;

std::vector<Volume> phantom_steps(v4d::PhantomKind kind, VoxelType type, Dims dims, uint32_t steps,
                                  double noise = -1) {
  v4d::PhantomOptions o;
  o.kind = kind;
  o.type = type;
  o.dims = dims;
  o.steps = steps;
  o.noise = noise;
  o.period_steps = 4;
  auto seq = v4d::make_phantom(o);
  std::vector<Volume> out(steps);
  for (uint32_t t = 0; t < steps; ++t) EXPECT_TRUE((*seq)->read_step(t, out[t]).ok());
  return out;
}

std::unique_ptr<v4d::InMemorySequence> as_sequence(const std::vector<Volume>& steps) {
  v4d::VolumeInfo info;
  info.dims = steps[0].dims();
  info.type = steps[0].type();
  info.spacing = {0.5, 0.75, 2.0};
  info.voxel_to_world = v4d::scaling_affine(info.spacing);
  info.voxel_to_world[0][3] = -12.5;
  info.time_step = 0.25;
  info.scale_slope = 2;
  info.metadata["source"] = "mvd test";
  return std::move(v4d::InMemorySequence::create(info, steps)).value();
}

std::unique_ptr<Reader> open_bytes(std::vector<uint8_t> bytes, ReaderOptions options = {}) {
  auto r = Reader::open(v4d::make_memory_source(std::move(bytes)), options);
  EXPECT_TRUE(r.ok()) << r.status().to_string();
  return r.ok() ? std::move(r).value() : nullptr;
}

std::vector<Volume> decode_all(Reader& reader) {
  std::vector<Volume> out;
  while (true) {
    auto frame = reader.next();
    if (!frame.ok()) {
      EXPECT_EQ(frame.status().code(), ErrorCode::kNotFound) << frame.status().to_string();
      break;
    }
    Volume v;
    EXPECT_TRUE(reader.reconstruct(v).ok());
    out.push_back(std::move(v));
  }
  return out;
}

EncoderOptions options_for(ErrorMode mode, double bound, Dims block = {8, 8, 8}, uint32_t gov = 4) {
  EncoderOptions o;
  o.mode = mode;
  o.error_bound = bound;
  o.block = block;
  o.gov_length = gov;
  return o;
}

const auto& kTypes = v4d::kAllVoxelTypes;

TEST(Mvd, given_lossless_expect_bit_exact_round_trip_for_every_type_and_geometry) {
  for (VoxelType type : kTypes) {
    // 37×29×13 with 8×8×8 blocks: partial edge blocks on every axis; 6 steps in GOVs of 4.
    const auto steps = phantom_steps(v4d::PhantomKind::kHeart, type, {37, 29, 13}, 6, 0.0);
    auto seq = as_sequence(steps);
    EncodeStats stats;
    auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0), &stats);
    ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
    EXPECT_EQ(stats.govs, 2u);
    EXPECT_EQ(stats.max_abs_error, 0.0);
    EXPECT_GT(stats.empty_blocks, 0u);
    auto reader = open_bytes(*bytes);
    ASSERT_TRUE(reader);
    EXPECT_TRUE(reader->info().volume == seq->info());
    EXPECT_FALSE(reader->info().index_rebuilt);
    const auto decoded = decode_all(*reader);
    ASSERT_EQ(decoded.size(), steps.size());
    for (size_t t = 0; t < steps.size(); ++t) EXPECT_TRUE(decoded[t] == steps[t]) << v4d::voxel_type_name(type) << " step " << t;
  }
}

TEST(Mvd, given_deflate_payloads_expect_a_1_0_file_decoding_within_the_same_bound) {
  const auto steps = phantom_steps(v4d::PhantomKind::kVessels, VoxelType::kU16, {40, 36, 20}, 5);
  auto seq = as_sequence(steps);
  for (ErrorMode mode : {ErrorMode::kLossless, ErrorMode::kMaxAbs}) {
    EncoderOptions zstd = options_for(mode, 20), deflate = zstd;
    deflate.payload_entropy = {v4d::EntropyCoder::kDeflate, 6};
    auto a = encode_to_memory(*seq, zstd), b = encode_to_memory(*seq, deflate);
    ASSERT_TRUE(a.ok() && b.ok());
    auto ra = open_bytes(*a), rb = open_bytes(*b);
    ASSERT_TRUE(ra && rb);
    // Lossy zstd files of integer voxels use the prequantized coding (1.2).
    EXPECT_EQ(ra->info().version_minor, mode == ErrorMode::kLossless ? 1 : 2);
    EXPECT_EQ(rb->info().version_minor, 0) << "deflate-only files stay readable by 1.0 decoders";
    const auto da = decode_all(*ra), db = decode_all(*rb);
    ASSERT_EQ(da.size(), steps.size());
    ASSERT_EQ(db.size(), steps.size());
    for (size_t t = 0; t < steps.size(); ++t) {
      if (mode == ErrorMode::kLossless) {
        EXPECT_TRUE(da[t] == steps[t] && db[t] == steps[t]) << "step " << t;
      } else {
        EXPECT_LE(v4d::compare_volumes(steps[t], da[t])->max_abs_error, 20.0) << "step " << t;
        EXPECT_LE(v4d::compare_volumes(steps[t], db[t])->max_abs_error, 20.0) << "step " << t;
      }
    }
  }
}

TEST(Mvd, given_periodic_data_expect_keyblocks_shared_across_time) {
  const auto steps = phantom_steps(v4d::PhantomKind::kHeart, VoxelType::kU16, {48, 48, 16}, 8, 0.0);
  auto seq = as_sequence(steps);
  EncodeStats stats;
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, {8, 8, 8}, 8), &stats);
  ASSERT_TRUE(bytes.ok());
  // Without noise the beat recurs exactly after 4 steps: steps 4..7 reuse the KeyBlocks of 0..3.
  EXPECT_LT(stats.voxel_keyblocks + stats.homogeneous_keyblocks, (stats.blocks - stats.empty_blocks) / 2);
  EXPECT_LT(bytes->size(), steps[0].byte_size() * 8 / 4);
}

class MvdBound : public ::testing::TestWithParam<std::tuple<VoxelType, double>> {};

TEST_P(MvdBound, given_max_abs_bound_expect_every_voxel_within_it) {
  const auto [type, fraction] = GetParam();
  const double bound = fraction * v4d::phantom_full_scale(type);
  const auto steps = phantom_steps(v4d::PhantomKind::kVessels, type, {40, 36, 20}, 6);
  auto seq = as_sequence(steps);
  EncodeStats stats;
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, bound), &stats);
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  const double effective = v4d::is_integer_voxel_type(type) ? std::floor(bound) : bound;
  EXPECT_LE(stats.max_abs_error, effective);
  auto reader = open_bytes(*bytes);
  const auto decoded = decode_all(*reader);
  ASSERT_EQ(decoded.size(), steps.size());
  for (size_t t = 0; t < steps.size(); ++t) {
    EXPECT_EQ(v4d::testing::voxels_beyond_bound(steps[t], decoded[t], effective), 0u)
        << v4d::voxel_type_name(type) << " step " << t;
  }
  if (effective > 0) {
    auto lossless = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0));
    EXPECT_LT(bytes->size(), lossless->size()) << "a bound must buy a smaller file";
  }
}

INSTANTIATE_TEST_SUITE_P(TypesAndBounds, MvdBound,
                         ::testing::Combine(::testing::ValuesIn(kTypes), ::testing::Values(0.0, 0.001, 0.01, 0.05)));

// spec/mvd.md §Error modes: in a lossy mode a NaN or infinite voxel decodes bit for bit, finite
// voxels within the bound; blocks holding them are stored exactly.
TEST(Mvd, given_non_finite_voxels_in_a_lossy_mode_expect_them_bit_for_bit_and_the_rest_within_the_bound) {
  const auto steps = v4d::testing::with_non_finite_voxels(
      phantom_steps(v4d::PhantomKind::kVessels, VoxelType::kF32, {40, 36, 20}, 6));
  auto seq = as_sequence(steps);
  for (ErrorMode mode : {ErrorMode::kMaxAbs, ErrorMode::kNed}) {
    const double bound = 0.01 * v4d::phantom_full_scale(VoxelType::kF32);
    auto bytes = encode_to_memory(*seq, options_for(mode, bound));
    ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
    auto reader = open_bytes(*bytes);
    v4d::testing::expect_non_finite_kept(steps, decode_all(*reader),
                                         mode == ErrorMode::kMaxAbs ? bound : std::numeric_limits<double>::infinity());
  }
}

TEST(Mvd, given_ned_bound_expect_every_block_within_it) {
  const auto steps = phantom_steps(v4d::PhantomKind::kAbdomen, VoxelType::kU16, {33, 30, 17}, 5);
  auto seq = as_sequence(steps);
  const double bound = 2.0;  // NED in stored units: sqrt(Σ Δ²) / M
  EncodeStats stats;
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kNed, bound), &stats);
  ASSERT_TRUE(bytes.ok());
  EXPECT_LE(stats.max_ned, bound);
  auto reader = open_bytes(*bytes);
  const auto decoded = decode_all(*reader);
  ASSERT_EQ(decoded.size(), steps.size());
  for (size_t t = 0; t < steps.size(); ++t) {
    for (uint64_t b = 0; b < reader->block_count(); ++b) {
      const Dims o = reader->block_origin(b), s = reader->block_shape(b);
      std::vector<uint16_t> a, c;
      for (uint32_t z = 0; z < s.z; ++z)
        for (uint32_t y = 0; y < s.y; ++y)
          for (uint32_t x = 0; x < s.x; ++x) {
            const uint64_t i = steps[t].index(o.x + x, o.y + y, o.z + z);
            a.push_back(steps[t].voxels<uint16_t>()[i]);
            c.push_back(decoded[t].voxels<uint16_t>()[i]);
          }
      EXPECT_LE(v4d::normalized_euclidean_distance<uint16_t>(a, c), bound) << "step " << t << " block " << b;
    }
  }
}

TEST(Mvd, given_same_input_expect_same_bytes_whatever_the_thread_count) {
  const auto steps = phantom_steps(v4d::PhantomKind::kVessels, VoxelType::kU16, {40, 40, 24}, 5);
  auto seq = as_sequence(steps);
  v4d::ThreadPool one(1), three(3);
  auto o = options_for(ErrorMode::kMaxAbs, 20);
  o.pool = &one;
  auto a = encode_to_memory(*seq, o);
  o.pool = &three;
  auto b = encode_to_memory(*seq, o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
}

TEST(Mvd, given_random_seeks_expect_the_same_steps_as_a_linear_decode) {
  const auto steps = phantom_steps(v4d::PhantomKind::kHeart, VoxelType::kI16, {30, 30, 10}, 11);
  auto seq = as_sequence(steps);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, 30, {8, 8, 4}, 3));
  ASSERT_TRUE(bytes.ok());
  auto linear = decode_all(*open_bytes(*bytes));
  auto reader = open_bytes(*bytes);
  std::mt19937 rng(7);
  Volume v;
  for (int i = 0; i < 40; ++i) {
    const uint32_t t = rng() % steps.size();
    Status sought = reader->seek(t);
    ASSERT_TRUE(sought.ok()) << "seek " << t << ": " << sought.to_string();
    auto frame = reader->next();
    ASSERT_TRUE(frame.ok());
    EXPECT_EQ((*frame)->step, t);
    ASSERT_TRUE(reader->reconstruct(v).ok());
    EXPECT_TRUE(v == linear[t]) << "step " << t;
  }
  EXPECT_EQ(reader->seek(11).code(), ErrorCode::kNotFound);
}

// Noise-free steps at max-abs 20 in 8³ blocks and GOVs of 4: most blocks repeat from step to step.
v4d::Result<std::vector<uint8_t>> coherent_file(const std::vector<Volume>& steps) {
  auto seq = as_sequence(steps);
  return encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, 20, {8, 8, 8}, 4));
}

// Two volumes decoded into in turn, each holding the step before last, as a streaming renderer
// keeps them: rewriting only the blocks whose content differs gives reconstruct()'s bytes, within
// a GOV and across GOV boundaries (where the KeyBlocks carried over keep their content), also
// after a seek back.
TEST(Mvd, given_a_volume_holding_an_earlier_step_expect_reconstruct_over_to_equal_reconstruct) {
  const auto steps = phantom_steps(v4d::PhantomKind::kVessels, VoxelType::kU16, {32, 32, 16}, 11, 0.0);
  auto bytes = coherent_file(steps);
  ASSERT_TRUE(bytes.ok());
  auto reader = open_bytes(*bytes);
  auto linear = decode_all(*open_bytes(*bytes));
  ASSERT_EQ(linear.size(), steps.size());
  struct Held {
    Volume volume;
    std::vector<uint64_t> content;
  } held[2];
  uint32_t skipped = 0, skipped_at_gov_starts = 0;
  const auto decode_into = [&](Held& h) {
    auto frame = reader->next();
    ASSERT_TRUE(frame.ok());
    // A voxel of a block whose content is the same as the held step's is not written again:
    // marked here, it stays marked (then it is put back); any other block is rewritten whole.
    std::vector<uint8_t> same(reader->block_count(), 0);
    if (!h.content.empty()) {
      for (uint64_t b = 0; b < same.size(); ++b) same[b] = h.content[b] == (*frame)->content[b];
    }
    constexpr uint16_t kMark = 7777;
    const auto corner = [&](Volume& v, uint64_t b) -> uint16_t& {
      const Dims o = reader->block_origin(b);
      return v.voxels<uint16_t>()[v.index(o.x, o.y, o.z)];
    };
    if (h.volume.voxel_count() != 0) {
      for (uint64_t b = 0; b < same.size(); ++b) corner(h.volume, b) = kMark;
    }
    ASSERT_TRUE(reader->reconstruct_over(h.volume, h.content).ok());
    Volume want = linear[(*frame)->step];
    for (uint64_t b = 0; b < same.size(); ++b) {
      EXPECT_EQ(corner(h.volume, b), same[b] ? kMark : corner(want, b)) << "block " << b;
      skipped += same[b];
      if ((*frame)->step % 4 == 0) skipped_at_gov_starts += same[b];
      corner(h.volume, b) = corner(want, b);
    }
    EXPECT_TRUE(h.volume == linear[(*frame)->step]) << "step " << (*frame)->step;
    h.content.assign((*frame)->content.begin(), (*frame)->content.end());
  };
  for (uint32_t t = 0; t < steps.size(); ++t) decode_into(held[t % 2]);
  EXPECT_GT(skipped, 0u);
  EXPECT_GT(skipped_at_gov_starts, 0u);
  // Back to a step of the first GOV: both volumes now hold steps of the last one.
  ASSERT_TRUE(reader->seek(1).ok());
  decode_into(held[0]);
  decode_into(held[1]);
  // A table of the wrong size, or a volume of other dims, is not taken for this file's.
  ASSERT_TRUE(reader->seek(2).ok());
  ASSERT_TRUE(reader->next().ok());
  Volume v = steps[0];
  const std::vector<uint64_t> short_table(3, 0);
  ASSERT_TRUE(reader->reconstruct_over(v, short_table).ok());
  EXPECT_TRUE(v == linear[2]);
  Volume other(Dims{4, 4, 4}, VoxelType::kU16);
  ASSERT_TRUE(reader->reconstruct_over(other, held[0].content).ok());
  EXPECT_TRUE(other == linear[2]);
}

// Reading on into a GOV, the KeyBlocks of its first step that repeat the last step's (a coherent
// series, where the encoder codes the same voxels to the same bytes) are carried over, not
// decoded: the voxels are those of a reader that seeks to that step, the changed flags and
// content ids hold what they say, and a reader that seeks there carries nothing.
TEST(Mvd, given_a_gov_start_read_on_to_expect_repeated_keyblocks_carried_over) {
  const auto steps = phantom_steps(v4d::PhantomKind::kVessels, VoxelType::kU16, {32, 32, 16}, 12, 0.0);
  auto bytes = coherent_file(steps);
  ASSERT_TRUE(bytes.ok());
  auto reader = open_bytes(*bytes);
  auto seeking = open_bytes(*bytes);
  // Every location's voxels under each content id met so far.
  std::map<uint64_t, Volume> voxels_of;
  const auto block_of = [&](const Volume& v, uint64_t b) {
    const Dims o = reader->block_origin(b), e = reader->block_shape(b);
    Volume out(e, VoxelType::kU16);
    for (uint32_t z = 0; z < e.z; ++z)
      for (uint32_t y = 0; y < e.y; ++y)
        for (uint32_t x = 0; x < e.x; ++x) out.voxels<uint16_t>()[out.index(x, y, z)] = v.voxels<uint16_t>()[v.index(o.x + x, o.y + y, o.z + z)];
    return out;
  };
  Volume previous, v, w;
  uint32_t carried = 0, kept_at_gov_starts = 0;
  for (uint32_t t = 0; t < steps.size(); ++t) {
    auto frame = reader->next();
    ASSERT_TRUE(frame.ok());
    ASSERT_TRUE(reader->reconstruct(v).ok());
    const bool gov_start = t % 4 == 0;
    if (gov_start) {
      carried += (*frame)->carried;
      EXPECT_LE((*frame)->carried, (*frame)->new_voxels + (*frame)->new_homogeneous);
      ASSERT_TRUE(seeking->seek(t).ok());
      auto fresh = seeking->next();
      ASSERT_TRUE(fresh.ok());
      EXPECT_EQ((*fresh)->carried, 0u) << "step " << t;
      ASSERT_TRUE(seeking->reconstruct(w).ok());
      EXPECT_TRUE(v == w) << "step " << t;
      EXPECT_TRUE(std::equal((*frame)->table.begin(), (*frame)->table.end(), (*fresh)->table.begin(), (*fresh)->table.end()));
    }
    for (uint64_t b = 0; b < reader->block_count(); ++b) {
      const uint64_t id = (*frame)->content[b];
      EXPECT_EQ(id == kEmptyContent, (*frame)->table[b] == kEmptyBlock);
      if (id == kEmptyContent) continue;
      const Volume here = block_of(v, b);
      const auto [at, fresh_id] = voxels_of.try_emplace(id, here);
      EXPECT_TRUE(fresh_id || at->second == here) << "step " << t << " block " << b << ": content id " << id << " names other voxels";
      if (t > 0 && !(*frame)->changed[b]) {
        EXPECT_TRUE(block_of(previous, b) == here) << "step " << t << " block " << b << " flagged unchanged";
        kept_at_gov_starts += gov_start;
      }
    }
    previous = v;
  }
  EXPECT_GT(carried, 0u);
  EXPECT_GT(kept_at_gov_starts, 0u);
}

TEST(Mvd, given_block_api_expect_changed_flags_and_keyblock_views_consistent) {
  const auto steps = phantom_steps(v4d::PhantomKind::kVessels, VoxelType::kU16, {32, 32, 16}, 4, 0.0);
  auto seq = as_sequence(steps);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, {8, 8, 8}, 4));
  auto reader = open_bytes(*bytes);
  auto first = reader->next();
  ASSERT_TRUE(first.ok());
  EXPECT_TRUE(std::all_of((*first)->changed.begin(), (*first)->changed.end(), [](uint8_t c) { return c == 1; }));
  auto second = reader->next();
  ASSERT_TRUE(second.ok());
  size_t changed = 0;
  for (uint64_t b = 0; b < reader->block_count(); ++b) {
    changed += (*second)->changed[b];
    const uint32_t e = (*second)->table[b];
    if (e == kEmptyBlock) continue;
    auto kb = reader->keyblock(e);
    ASSERT_TRUE(kb.ok());
    EXPECT_EQ(kb->shape, reader->block_shape(b));
    EXPECT_LE(kb->first_use, 1u);
    EXPECT_GE(kb->last_volume_number, 1u);
  }
  EXPECT_LT(changed, reader->block_count() / 2) << "only the bolus moves";
  EXPECT_GT(changed, 0u);
}

TEST(Mvd, given_keyblocks_past_their_last_volume_expect_them_released) {
  // Noise-free vessels: most blocks stay put all GOV long, the bolus blocks change every step.
  const auto steps = phantom_steps(v4d::PhantomKind::kAbdomen, VoxelType::kU8, {32, 32, 16}, 8);
  auto seq = as_sequence(steps);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0, {8, 8, 8}, 8));
  auto reader = open_bytes(*bytes);
  size_t most = 0;
  for (int t = 0; t < 8; ++t) {
    ASSERT_TRUE(reader->next().ok());
    most = std::max(most, reader->live_keyblocks());
  }
  // Abdomen changes everywhere: each step's KeyBlocks die with it, so the pool never holds more
  // than about one step's worth.
  EXPECT_LE(most, 2 * reader->block_count());
}

// --- damage ------------------------------------------------------------------------------------

std::vector<uint8_t> small_file(uint32_t steps = 8, uint32_t gov = 2) {
  auto volumes = phantom_steps(v4d::PhantomKind::kHeart, VoxelType::kU16, {24, 20, 12}, steps);
  auto seq = as_sequence(volumes);
  return std::move(encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, 10, {8, 8, 8}, gov))).value();
}

TEST(MvdDamage, given_truncation_expect_every_complete_gov_still_decodes) {
  const auto bytes = small_file();
  auto full = open_bytes(bytes);
  const auto govs = full->info().govs;
  const auto reference = decode_all(*full);
  ASSERT_EQ(govs.size(), 4u);
  for (size_t cut = govs[0].offset; cut < bytes.size(); cut += 37) {
    std::vector<uint8_t> part(bytes.begin(), bytes.begin() + static_cast<ptrdiff_t>(cut));
    auto reader = Reader::open(v4d::make_memory_source(part));
    ASSERT_TRUE(reader.ok()) << "cut " << cut << ": " << reader.status().to_string();
    EXPECT_TRUE((*reader)->info().index_rebuilt);
    size_t complete = 0;
    for (const GovInfo& g : govs) complete += g.offset + g.size <= cut;
    EXPECT_EQ((*reader)->info().govs.size(), complete) << "cut " << cut;
    Volume v;
    for (const GovInfo& g : (*reader)->info().govs) {
      ASSERT_TRUE((*reader)->seek(g.first_step).ok());
      for (uint32_t t = g.first_step; t < g.first_step + g.step_count; ++t) {
        ASSERT_TRUE((*reader)->next().ok());
        ASSERT_TRUE((*reader)->reconstruct(v).ok());
        EXPECT_TRUE(v == reference[t]) << "cut " << cut << " step " << t;
      }
    }
  }
  ReaderOptions strict;
  strict.strict = true;
  EXPECT_FALSE(Reader::open(v4d::make_memory_source(std::vector<uint8_t>(bytes.begin(), bytes.end() - 1)), strict).ok());
}

TEST(MvdDamage, given_flipped_bytes_expect_errors_and_untouched_govs_bit_exact) {
  const auto bytes = small_file();
  auto full = open_bytes(bytes);
  const auto govs = full->info().govs;
  const auto reference = decode_all(*full);
  for (size_t i = 0; i < bytes.size(); i += 7) {
    auto damaged = bytes;
    damaged[i] ^= 0x40;
    auto reader = Reader::open(v4d::make_memory_source(damaged));
    if (!reader.ok()) {
      EXPECT_LT(i, govs[0].offset) << "only header damage may refuse the whole file";
      continue;
    }
    Volume v;
    for (const GovInfo& g : (*reader)->info().govs) {
      const bool touched = i >= g.offset && i < g.offset + g.size;
      if (!(*reader)->seek(g.first_step).ok()) {
        EXPECT_TRUE(touched) << "byte " << i;
        continue;
      }
      for (uint32_t t = g.first_step; t < g.first_step + g.step_count; ++t) {
        auto frame = (*reader)->next();
        if (!frame.ok()) {
          EXPECT_TRUE(touched) << "byte " << i << " step " << t << ": " << frame.status().to_string();
          break;
        }
        ASSERT_TRUE((*reader)->reconstruct(v).ok());
        EXPECT_TRUE(v == reference[t]) << "byte " << i << " flipped, step " << t << " decoded wrong voxels";
      }
    }
  }
}

TEST(MvdHostile, given_bad_header_fields_expect_clear_errors) {
  const auto bytes = small_file(2, 2);
  auto expect_error = [&](size_t offset, uint8_t value, ErrorCode code, const char* field) {
    auto damaged = bytes;
    damaged[offset] = value;
    auto r = Reader::open(v4d::make_memory_source(damaged));
    ASSERT_FALSE(r.ok()) << "byte " << offset;
    EXPECT_EQ(r.status().code(), code) << r.status().to_string();
    if (field) {
      EXPECT_EQ(r.status().field(), field) << r.status().to_string();
    }
  };
  expect_error(0, 0x88, ErrorCode::kCorrupt, "magic");
  expect_error(8, 2, ErrorCode::kUnsupported, "version_major");
  expect_error(20, 0x7F, ErrorCode::kChecksumMismatch, "header_crc32");
  EXPECT_EQ(Reader::open(v4d::make_memory_source({})).status().code(), ErrorCode::kTruncated);
  EXPECT_EQ(Reader::open(v4d::make_memory_source(std::vector<uint8_t>(bytes.begin(), bytes.begin() + 100))).status().code(),
            ErrorCode::kTruncated);
}

TEST(MvdHostile, given_sealed_but_invalid_header_fields_expect_the_field_named) {
  const auto bytes = small_file(2, 2);
  struct Case { size_t offset; uint8_t value; const char* field; };
  for (Case c : {Case{44, 1, "reserved0"}, Case{16, 0, "dims"}, Case{32, 9, "voxel_type"}, Case{33, 7, "error_mode"},
                 Case{82, 1, "reserved1"}}) {
    auto damaged = bytes;
    if (c.field == std::string("dims")) std::memset(damaged.data() + 16, 0, 4);
    else damaged[c.offset] = c.value;
    auto r = Reader::open(v4d::make_memory_source(v4d::testing::reseal_file_header(damaged)));
    ASSERT_FALSE(r.ok()) << c.field;
    EXPECT_EQ(r.status().field(), c.field) << r.status().to_string();
  }
}

// The voxel types of MVD 1.3.
const VoxelType kWideTypes[] = {VoxelType::kI32, VoxelType::kU32, VoxelType::kF64};

TEST(MvdWideTypes, given_extreme_i32_u32_f64_steps_expect_lossless_bit_exact_including_nan_payloads) {
  for (VoxelType type : kWideTypes) {
    for (auto entropy : {v4d::EntropyOptions{}, v4d::EntropyOptions{v4d::EntropyCoder::kDeflate, 6}}) {
      const auto steps = v4d::testing::extreme_steps(type, {29, 23, 11}, 5, /*specials=*/true);
      auto seq = as_sequence(steps);
      auto o = options_for(ErrorMode::kLossless, 0, {8, 8, 4}, 3);
      o.payload_entropy = entropy;
      auto bytes = encode_to_memory(*seq, o);
      ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
      auto reader = open_bytes(*bytes);
      ASSERT_TRUE(reader);
      EXPECT_EQ(reader->info().version_minor, 3) << "voxel types 5..7 need MVD 1.3, deflate or not";
      EXPECT_TRUE(reader->info().volume == seq->info());
      const auto decoded = decode_all(*reader);
      ASSERT_EQ(decoded.size(), steps.size());
      for (size_t t = 0; t < steps.size(); ++t) {
        EXPECT_TRUE(std::equal(decoded[t].bytes().begin(), decoded[t].bytes().end(), steps[t].bytes().begin()))
            << v4d::voxel_type_name(type) << " step " << t;
      }
    }
  }
}

TEST(MvdWideTypes, given_max_abs_on_extreme_steps_expect_every_voxel_of_every_step_within_it_exactly) {
  for (VoxelType type : kWideTypes) {
    // f64: bounds below, at and far above the spacing of doubles near 2^60 (256).
    for (double bound : {0.75, 1.0, 300.0, 70000.0, 3e9}) {
      const auto steps = v4d::testing::extreme_steps(type, {29, 23, 11}, 5);
      auto seq = as_sequence(steps);
      EncodeStats stats;
      auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, bound, {8, 8, 4}, 3), &stats);
      ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
      auto reader = open_bytes(*bytes);
      ASSERT_TRUE(reader);
      const auto decoded = decode_all(*reader);
      ASSERT_EQ(decoded.size(), steps.size());
      const double effective = v4d::is_integer_voxel_type(type) ? std::floor(bound) : bound;
      for (size_t t = 0; t < steps.size(); ++t) {
        EXPECT_EQ(v4d::testing::voxels_beyond_bound(steps[t], decoded[t], effective), 0u)
            << v4d::voxel_type_name(type) << " bound " << bound << " step " << t;
      }
    }
  }
}

TEST(MvdWideTypes, given_the_new_types_expect_the_same_bytes_whatever_the_thread_count) {
  for (VoxelType type : kWideTypes) {
    for (ErrorMode mode : {ErrorMode::kLossless, ErrorMode::kMaxAbs}) {
      auto seq = as_sequence(v4d::testing::extreme_steps(type, {40, 32, 12}, 4));
      v4d::ThreadPool one(1), three(3);
      auto o = options_for(mode, 500, {8, 8, 4}, 2);
      o.pool = &one;
      auto a = encode_to_memory(*seq, o);
      o.pool = &three;
      auto b = encode_to_memory(*seq, o);
      ASSERT_TRUE(a.ok() && b.ok());
      EXPECT_EQ(*a, *b) << v4d::voxel_type_name(type);
    }
  }
}

TEST(MvdWideTypes, given_ned_on_the_new_types_expect_refused_naming_the_type) {
  for (VoxelType type : kWideTypes) {
    auto seq = as_sequence(v4d::testing::extreme_steps(type, {8, 8, 4}, 2));
    auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kNed, 0.5));
    ASSERT_FALSE(bytes.ok());
    EXPECT_EQ(bytes.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(bytes.status().message().find(v4d::voxel_type_name(type)), std::string::npos) << bytes.status().message();
  }
}

TEST(MvdWideTypes, given_a_lossy_f64_step_with_nan_and_infinities_expect_them_bit_for_bit_and_the_rest_within_the_bound) {
  auto steps = v4d::testing::extreme_steps(VoxelType::kF64, {16, 16, 8}, 2, /*specials=*/true);
  auto seq = as_sequence(steps);
  auto bytes = encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, 1));
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  auto reader = open_bytes(*bytes);
  v4d::testing::expect_non_finite_kept(steps, decode_all(*reader), 1);
}

TEST(MvdWideTypes, given_files_of_types_1_to_4_expect_the_minor_versions_of_before) {
  for (VoxelType type : {VoxelType::kU8, VoxelType::kU16, VoxelType::kI16, VoxelType::kF32}) {
    auto seq = as_sequence(phantom_steps(v4d::PhantomKind::kHeart, type, {16, 16, 8}, 2));
    auto lossless = encode_to_memory(*seq, options_for(ErrorMode::kLossless, 0));
    ASSERT_TRUE(lossless.ok());
    EXPECT_EQ(open_bytes(*lossless)->info().version_minor, 1) << v4d::voxel_type_name(type);
  }
}

TEST(MvdHostile, given_a_header_whose_voxel_type_is_changed_expect_errors_or_voxels_never_a_crash) {
  auto seq = as_sequence(v4d::testing::extreme_steps(VoxelType::kF64, {20, 16, 8}, 3));
  const auto bytes = std::move(encode_to_memory(*seq, options_for(ErrorMode::kMaxAbs, 1000, {8, 8, 4}, 2))).value();
  v4d::testing::expect_every_voxel_type_code_refused_or_read<Reader>(bytes);
}

}  // namespace
}  // namespace mvd

namespace mvd {
namespace {

// `steps` encoded at max-abs 40 with half the bound for quantization and with the automatic share:
// the automatic file must be no larger (smaller where `strictly`), and spend the whole bound on
// quantization.
void expect_automatic_share_to_spend_the_bound_on_quantization(const std::vector<Volume>& steps, Dims block, bool strictly) {
  auto seq = as_sequence(steps);
  auto fixed = options_for(ErrorMode::kMaxAbs, 40, block, 6);
  fixed.quantizer_share = 0.5;
  auto automatic = fixed;
  automatic.quantizer_share = -1;
  EncodeStats fixed_stats, auto_stats;
  auto a = encode_to_memory(*seq, fixed, &fixed_stats);
  auto b = encode_to_memory(*seq, automatic, &auto_stats);
  ASSERT_TRUE(a.ok() && b.ok());
  if (strictly) {
    EXPECT_LT(b->size(), a->size());
  } else {
    EXPECT_LE(b->size(), a->size());
  }
  EXPECT_LE(auto_stats.max_abs_error, 40.0);
  EXPECT_GT(auto_stats.max_abs_error, 20.0) << "the whole bound went to quantization";
}

TEST(Mvd, given_noise_dominated_data_expect_automatic_share_to_spend_the_bound_on_quantization) {
  // Scanner noise keeps successive blocks far apart: clustering cannot share, so the automatic
  // share must do at least as well as the fixed half-and-half split, within the same bound.
  expect_automatic_share_to_spend_the_bound_on_quantization(phantom_steps(v4d::PhantomKind::kHeart, VoxelType::kU16, {48, 48, 24}, 6),
                                                            {16, 16, 8}, true);
}

TEST(Mvd, given_coherent_data_whose_changes_lie_far_apart_expect_automatic_share_to_spend_the_bound_on_quantization) {
  // Without noise most blocks stay as they were, and those share KeyBlocks at any share; the
  // blocks that change do so by far more than clustering could absorb. The automatic share must
  // judge by the changing blocks alone.
  expect_automatic_share_to_spend_the_bound_on_quantization(
      phantom_steps(v4d::PhantomKind::kVessels, VoxelType::kU16, {128, 128, 64}, 6, 0.0), {32, 32, 16}, false);
}

// A tiny volume costs its raw bytes plus a fixed cost and its metadata entries (8 bytes each
// plus key and value), nothing that grows with a block or octree size it does not fill: the
// figures README.md states. The metadata here is what a NIfTI input carries.
TEST(Mvd, given_1x1x1x1_and_2x2x2x1_volumes_expect_raw_bytes_plus_a_fixed_cost) {
  constexpr uint64_t kFixedCost = 412;
  for (const auto& tiny : v4d::testing::tiny_volume_cases()) {
    auto bytes = encode_to_memory(*tiny.sequence, EncoderOptions{});
    ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
    EXPECT_LE(bytes->size(), tiny.raw_bytes + tiny.metadata_bytes + kFixedCost) << tiny.name;
  }
}

}  // namespace
}  // namespace mvd
