#include "render/brick_source.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <tuple>

#include "dllo/encoder.h"
#include "mvd/encoder.h"
#include "render/ray_caster.h"
#include "v4d/byte_source.h"
#include "v4d/phantom.h"

namespace render {
namespace {

std::unique_ptr<v4d::VolumeSequence> vessels(uint32_t steps) {
  v4d::PhantomOptions o;
  o.dims = {48, 40, 24};
  o.steps = steps;
  o.noise = 0;  // coherent: most of the volume stays the same
  auto seq = v4d::make_phantom(o);
  EXPECT_TRUE(seq.ok());
  return std::move(*seq);
}

std::vector<uint8_t> mvd_bytes_of(v4d::VolumeSequence& input, uint32_t gov_length) {
  mvd::EncoderOptions o;
  o.gov_length = gov_length;
  o.mode = mvd::ErrorMode::kMaxAbs;
  o.error_bound = 40;
  auto bytes = mvd::encode_to_memory(input, o);
  EXPECT_TRUE(bytes.ok());
  return bytes.ok() ? std::move(*bytes) : std::vector<uint8_t>{};
}
std::vector<uint8_t> dllo_bytes_of(v4d::VolumeSequence& input, uint32_t gov_length) {
  dllo::EncoderOptions o;
  o.gov_length = gov_length;
  o.min_leaf_level = 3;
  auto bytes = dllo::encode_to_memory(input, o);
  EXPECT_TRUE(bytes.ok());
  return bytes.ok() ? std::move(*bytes) : std::vector<uint8_t>{};
}
// Sources over a file in memory; with `lookahead`, a second reader of it decodes GOV starts ahead.
template <class Reader, class Make>
std::unique_ptr<BrickSource> source_over(const std::vector<uint8_t>& bytes, bool lookahead, Make make) {
  auto reader = Reader::open(v4d::make_memory_source(std::vector<uint8_t>(bytes)));
  EXPECT_TRUE(reader.ok()) << reader.status().to_string();
  if (!reader.ok()) return nullptr;
  std::unique_ptr<Reader> spare;
  if (lookahead) {
    auto second = Reader::open(v4d::make_memory_source(std::vector<uint8_t>(bytes)));
    EXPECT_TRUE(second.ok());
    if (second.ok()) spare = std::move(*second);
  }
  return make(std::move(*reader), std::move(spare));
}
std::unique_ptr<BrickSource> mvd_source_over(const std::vector<uint8_t>& bytes, bool lookahead = false) {
  return source_over<mvd::Reader>(bytes, lookahead, [](auto r, auto s) { return mvd_brick_source(std::move(r), std::move(s)); });
}
std::unique_ptr<BrickSource> dllo_source_over(const std::vector<uint8_t>& bytes, bool lookahead = false) {
  return source_over<dllo::Reader>(bytes, lookahead, [](auto r, auto s) { return dllo_brick_source(std::move(r), std::move(s)); });
}
// Sources over the phantom encoded in memory, GOVs of gov_length steps.
std::unique_ptr<BrickSource> mvd_source_of(v4d::VolumeSequence& input, uint32_t gov_length, bool lookahead = false) {
  return mvd_source_over(mvd_bytes_of(input, gov_length), lookahead);
}
std::unique_ptr<BrickSource> dllo_source_of(v4d::VolumeSequence& input, uint32_t gov_length, bool lookahead = false) {
  return dllo_source_over(dllo_bytes_of(input, gov_length), lookahead);
}

// The boxes in a canonical order: a source that compares a whole volume finds the same boxes as
// one that compares its blocks one by one (both cut them on the volume's grid of 8³ pieces
// where the blocks are multiples of 8), in another order.
std::vector<VoxelBox> sorted(std::vector<VoxelBox> boxes) {
  const auto key = [](const VoxelBox& b) {
    return std::tuple(b.origin.z, b.origin.y, b.origin.x, b.extent.z, b.extent.y, b.extent.x);
  };
  std::sort(boxes.begin(), boxes.end(), [&](const VoxelBox& p, const VoxelBox& q) { return key(p) < key(q); });
  return boxes;
}

// The next frames of a and b are of `step` and equal: steps, volumes, bricks and changed regions,
// but that b may flag as changed a brick that a does not (a source that took a look-ahead's
// step over compares its reader's first step with none before it).
// With prefetch, b's prefetch() is called after its next(), as playback's decode thread does.
void expect_same_next(BrickSource& a, BrickSource& b, uint32_t step, bool prefetch) {
  auto fa = a.next();
  auto fb = b.next();
  ASSERT_TRUE(fa.ok() && fb.ok()) << b.format() << " step " << step;
  if (prefetch) b.prefetch();
  const BrickFrame& x = **fa;
  const BrickFrame& y = **fb;
  EXPECT_EQ(y.step, step) << b.format();
  EXPECT_EQ(x.step, y.step);
  EXPECT_EQ(x.all_changed, y.all_changed);
  EXPECT_EQ(sorted(x.changed), sorted(y.changed)) << b.format() << " step " << step;
  ASSERT_EQ(x.bricks.size(), y.bricks.size());
  for (size_t i = 0; i < x.bricks.size(); ++i) {
    EXPECT_EQ(x.bricks[i].box, y.bricks[i].box);
    EXPECT_EQ(x.bricks[i].kind, y.bricks[i].kind);
    EXPECT_EQ(x.bricks[i].value, y.bricks[i].value);
    EXPECT_TRUE(y.bricks[i].changed || !x.bricks[i].changed) << b.format() << " step " << step << " brick " << i;
  }
  EXPECT_TRUE(std::equal(x.volume->bytes().begin(), x.volume->bytes().end(), y.volume->bytes().begin(), y.volume->bytes().end()))
      << b.format() << " step " << step;
}

// Every voxel outside the frame's changed regions, or in a brick not flagged changed, equals the
// previous frame's; the bricks cover every voxel that is not background.
void expect_frames_consistent(BrickSource& source) {
  v4d::Volume previous;
  for (uint32_t t = 0; t < source.step_count(); ++t) {
    auto frame = source.next();
    ASSERT_TRUE(frame.ok()) << frame.status().to_string();
    const BrickFrame& f = **frame;
    EXPECT_EQ(f.step, t);
    const v4d::Volume& v = *f.volume;
    std::vector<uint8_t> covered(v.voxel_count(), 0), changed(v.voxel_count(), 0);
    auto paint = [&](const VoxelBox& b, std::vector<uint8_t>& mask) {
      for (uint32_t z = b.origin.z; z < b.origin.z + b.extent.z; ++z)
        for (uint32_t y = b.origin.y; y < b.origin.y + b.extent.y; ++y)
          for (uint32_t x = b.origin.x; x < b.origin.x + b.extent.x; ++x) mask[v.index(x, y, z)] = 1;
    };
    for (const Brick& b : f.bricks) paint(b.box, covered);
    for (const VoxelBox& b : f.changed) paint(b, changed);
    // A brick flagged unchanged holds the previous frame's voxels.
    std::vector<uint8_t> kept(t > 0 ? v.voxel_count() : 0, 0);
    for (const Brick& b : f.bricks) {
      if (t > 0 && !b.changed) paint(b.box, kept);
    }
    for (uint64_t i = 0; i < v.voxel_count(); ++i) {
      if (!covered[i]) {
        ASSERT_EQ(v.value_at(i), f.background) << "step " << t << " voxel " << i;
      }
      if (t > 0 && (!changed[i] || kept[i])) {
        ASSERT_EQ(v.value_at(i), previous.value_at(i)) << "step " << t << " voxel " << i;
      }
    }
    EXPECT_EQ(f.all_changed, t == 0);
    previous = v;
  }
  EXPECT_EQ(source.next().status().code(), v4d::ErrorCode::kNotFound);
}

TEST(BrickSource, MvdFramesTrackChangesAcrossGovs) {
  auto input = vessels(6);
  auto source = mvd_source_of(*input, 4);
  EXPECT_EQ(source->format(), "mvd");
  expect_frames_consistent(*source);
}

TEST(BrickSource, DlloFramesTrackChangesAcrossKeyFrames) {
  auto input = vessels(6);
  auto source = dllo_source_of(*input, 4);
  EXPECT_EQ(source->format(), "dllo");
  expect_frames_consistent(*source);
}

TEST(BrickSource, DenseFramesFindChangesByComparison) {
  auto source = dense_brick_source(vessels(4));
  expect_frames_consistent(*source);
}

// Each changed region is its 8³ piece shrunk to the voxels that differ: a renderer grows every
// region by its stencil, so a loose box would make it cast again what did not change.
TEST(BrickSource, ChangedRegionsAreTightAroundTheDifferingVoxels) {
  const v4d::Dims dims{20, 17, 12};
  v4d::Volume a(dims, v4d::VoxelType::kU16);
  for (size_t i = 0; i < a.voxel_count(); ++i) a.voxels<uint16_t>()[i] = static_cast<uint16_t>(i % 997);
  v4d::Volume b = a;
  EXPECT_TRUE(changed_regions(a, b).empty());
  b.voxels<uint16_t>()[b.index(5, 6, 3)] += 1;  // alone in piece (0, 0, 0)
  b.voxels<uint16_t>()[b.index(9, 15, 2)] += 1;  // two voxels of piece (1, 1, 0)
  b.voxels<uint16_t>()[b.index(14, 9, 7)] += 1;
  for (uint32_t z = 8; z < 12; ++z)  // all of the clipped piece (2, 2, 1)
    for (uint32_t y = 16; y < 17; ++y)
      for (uint32_t x = 16; x < 20; ++x) b.voxels<uint16_t>()[b.index(x, y, z)] += 1;
  const std::vector<VoxelBox> expected = {VoxelBox{{5, 6, 3}, {1, 1, 1}}, VoxelBox{{9, 9, 2}, {6, 7, 6}},
                                          VoxelBox{{16, 16, 8}, {4, 1, 4}}};
  EXPECT_EQ(changed_regions(a, b), expected);
}

// One voxel changed anywhere, of any type, is found as exactly itself: pieces clipped to widths
// of 1 to 8 voxels (rows of 1 to 32 bytes, compared 8 bytes at a time and then byte by byte) and
// every byte of the voxel.
TEST(BrickSource, ChangedRegionsFindEveryByteOfEveryVoxel) {
  const v4d::Dims dims{13, 3, 2};  // pieces of 8 and 5 voxels along x
  for (const v4d::VoxelType type : {v4d::VoxelType::kU8, v4d::VoxelType::kU16, v4d::VoxelType::kF32}) {
    v4d::Volume a(dims, type);
    for (size_t i = 0; i < a.bytes().size(); ++i) a.bytes()[i] = static_cast<uint8_t>(i * 7 + 3);
    const size_t vs = v4d::voxel_size(type);
    for (uint32_t z = 0; z < dims.z; ++z)
      for (uint32_t y = 0; y < dims.y; ++y)
        for (uint32_t x = 0; x < dims.x; ++x)
          for (size_t byte = 0; byte < vs; ++byte) {
            v4d::Volume b = a;
            b.bytes()[a.index(x, y, z) * vs + byte] ^= 0x10;
            const std::vector<VoxelBox> expected = {VoxelBox{{x, y, z}, {1, 1, 1}}};
            ASSERT_EQ(changed_regions(a, b), expected) << "type " << int(type) << " at " << x << "," << y << "," << z << " byte " << byte;
          }
  }
}

// prefetch() between next() calls (as playback's decode thread makes them) changes no frame:
// same steps, volumes, bricks and changed regions, across GOV boundaries and after a seek.
TEST(BrickSource, PrefetchLeavesEveryFrameAsItWas) {
  auto input = vessels(7);
  for (int format = 0; format < 2; ++format) {
    auto plain = format == 0 ? mvd_source_of(*input, 3) : dllo_source_of(*input, 3);
    auto ahead = format == 0 ? mvd_source_of(*input, 3) : dllo_source_of(*input, 3);
    const auto expect_same_next = [&](uint32_t step) { render::expect_same_next(*plain, *ahead, step, true); };
    ASSERT_TRUE(plain->seek(0).ok() && ahead->seek(0).ok());
    for (uint32_t t = 0; t < 7; ++t) expect_same_next(t);
    // A seek drops what was prefetched: after step 2 the reader has decoded step 3 (a GOV start).
    ASSERT_TRUE(plain->seek(1).ok() && ahead->seek(1).ok());
    expect_same_next(1);
    expect_same_next(2);
    ASSERT_TRUE(plain->seek(5).ok() && ahead->seek(5).ok());
    expect_same_next(5);
  }
}

// A second reader decoding each GOV's first step ahead, on a thread of the source's own, changes
// no frame either: across GOV starts, with and without prefetch(), and after seeks that land on a
// GOV start, inside a GOV, or back before a look-ahead under way.
TEST(BrickSource, LookaheadLeavesEveryFrameAsItWas) {
  auto input = vessels(10);
  for (int format = 0; format < 2; ++format) {
    const std::vector<uint8_t> bytes = format == 0 ? mvd_bytes_of(*input, 3) : dllo_bytes_of(*input, 3);
    const auto open = [&](bool lookahead) { return format == 0 ? mvd_source_over(bytes, lookahead) : dllo_source_over(bytes, lookahead); };
    auto plain = open(false);
    for (const bool prefetch : {false, true}) {
      auto ahead = open(true);
      ASSERT_TRUE(plain && ahead);
      ASSERT_TRUE(plain->seek(0).ok() && ahead->seek(0).ok());
      for (uint32_t t = 0; t < 10; ++t) expect_same_next(*plain, *ahead, t, prefetch);
      EXPECT_EQ(ahead->next().status().code(), v4d::ErrorCode::kNotFound);
      for (const uint32_t at : {6u, 4u, 1u, 8u}) {  // a GOV start, inside GOVs, one step before a GOV start
        ASSERT_TRUE(plain->seek(at).ok() && ahead->seek(at).ok());
        for (uint32_t t = at; t < std::min(at + 4, 10u); ++t) expect_same_next(*plain, *ahead, t, prefetch);
      }
      ASSERT_TRUE(ahead->seek(0).ok());  // dropped with a look-ahead of step 3 under way
      ASSERT_TRUE(ahead->next().ok());
    }
  }
}

// On a coherent series a source reads on into each GOV, whose repeated KeyBlocks or leaves its
// reader need not decode (mvd::StepFrame::carried, dllo::StepFrame::carried), rather than take
// the look-ahead's decode of it from scratch: so the GOV starts flag as unchanged the bricks
// whose voxels stayed, with a spare reader or not.
TEST(BrickSource, SourcesReadOnIntoTheGovsOfACoherentSeries) {
  v4d::PhantomOptions p;
  p.dims = {64, 64, 32};
  p.steps = 12;
  p.noise = 0;
  auto input = v4d::make_phantom(p);
  ASSERT_TRUE(input.ok());
  mvd::EncoderOptions o;
  o.gov_length = 4;
  o.mode = mvd::ErrorMode::kMaxAbs;
  o.error_bound = 40;
  o.block = {8, 8, 8};
  auto mvd_file = mvd::encode_to_memory(**input, o);
  ASSERT_TRUE(mvd_file.ok());
  const std::vector<uint8_t> dllo_file = dllo_bytes_of(**input, 4);
  for (int format = 0; format < 2; ++format) {
    for (const bool lookahead : {false, true}) {
      auto source = format == 0 ? mvd_source_over(*mvd_file, lookahead) : dllo_source_over(dllo_file, lookahead);
      ASSERT_TRUE(source);
      for (uint32_t t = 0; t < 12; ++t) {
        auto frame = source->next();
        ASSERT_TRUE(frame.ok());
        source->prefetch();
        if (t == 0 || t % 4 != 0) continue;
        const auto& bricks = (*frame)->bricks;
        EXPECT_TRUE(std::any_of(bricks.begin(), bricks.end(), [](const Brick& b) { return !b.changed; }))
            << source->format() << " step " << t << (lookahead ? " with" : " without") << " a look-ahead";
      }
    }
  }
}

// Where GOV `gov` of a file lies: its offset and size in bytes ({0, 0} where it cannot be read).
template <class Reader>
std::pair<uint64_t, uint64_t> gov_bytes(const std::vector<uint8_t>& bytes, size_t gov) {
  auto reader = Reader::open(v4d::make_memory_source(std::vector<uint8_t>(bytes)));
  EXPECT_TRUE(reader.ok());
  if (!reader.ok() || (*reader)->info().govs.size() <= gov) return {0, 0};
  return {(*reader)->info().govs[gov].offset, (*reader)->info().govs[gov].size};
}

// Where a GOV is damaged, a source with a look-ahead yields what one without does: the same
// frames of the intact GOVs and the same errors, step for step.
TEST(BrickSource, LookaheadOverADamagedGovYieldsWhatTheReaderDoes) {
  auto input = vessels(9);
  for (int format = 0; format < 2; ++format) {
    std::vector<uint8_t> bytes = format == 0 ? mvd_bytes_of(*input, 3) : dllo_bytes_of(*input, 3);
    const auto [offset, size] = format == 0 ? gov_bytes<mvd::Reader>(bytes, 1) : gov_bytes<dllo::Reader>(bytes, 1);
    ASSERT_GT(size, 16u);
    for (uint64_t i = offset + size / 2; i < offset + size / 2 + 8; ++i) bytes[i] ^= 0x5a;
    auto plain = format == 0 ? mvd_source_over(bytes) : dllo_source_over(bytes);
    auto ahead = format == 0 ? mvd_source_over(bytes, true) : dllo_source_over(bytes, true);
    ASSERT_TRUE(plain && ahead);
    int errors = 0;
    for (int call = 0; call < 12; ++call) {
      auto a = plain->next();
      auto b = ahead->next();
      ahead->prefetch();
      ASSERT_EQ(a.ok(), b.ok()) << "call " << call;
      if (!a.ok()) {
        ++errors;
        EXPECT_EQ(a.status().code(), b.status().code());
        EXPECT_EQ(a.status().message(), b.status().message());
        continue;
      }
      EXPECT_EQ((*a)->step, (*b)->step);
      EXPECT_TRUE(std::equal((*a)->volume->bytes().begin(), (*a)->volume->bytes().end(), (*b)->volume->bytes().begin(),
                             (*b)->volume->bytes().end()))
          << "step " << (*a)->step;
    }
    EXPECT_GT(errors, 0) << "the damage shows";
  }
}

TEST(BrickSource, SeekRestartsTracking) {
  auto source = dense_brick_source(vessels(4));
  ASSERT_TRUE(source->next().ok());
  ASSERT_TRUE(source->seek(2).ok());
  auto frame = source->next();
  ASSERT_TRUE(frame.ok());
  EXPECT_EQ((*frame)->step, 2u);
  EXPECT_TRUE((*frame)->all_changed);
  EXPECT_FALSE(source->seek(9).ok());
}

// Playback from a DLLO file with reuse gives the images of rendering each decoded step afresh.
TEST(BrickSource, DlloPlaybackWithReuseEqualsFreshRenders) {
  auto input = vessels(5);
  dllo::EncoderOptions o;
  o.min_leaf_level = 3;
  o.gov_length = 3;
  auto bytes = dllo::encode_to_memory(*input, o);
  ASSERT_TRUE(bytes.ok());
  auto reader = dllo::Reader::open(v4d::make_memory_source(std::move(*bytes)));
  ASSERT_TRUE(reader.ok());
  auto source = dllo_brick_source(std::move(*reader));
  RenderSettings s;
  s.camera.width = 56;
  s.camera.height = 48;
  s.tf = *preset_transfer_function("vessels", 0, 4095);
  RayCaster playing({32, true, true, true, 1.0});  // always reuse: this checks reuse, not when to
  uint64_t rendered = 0;
  for (uint32_t t = 0; t < 5; ++t) {
    auto frame = source->next();
    ASSERT_TRUE(frame.ok());
    auto image = playing.render(**frame, s);
    ASSERT_TRUE(image.ok());
    if (t > 0) rendered += playing.last_stats().pixels_rendered;
    RayCaster fresh({32, true, true});  // the playing caster's blocks
    ASSERT_EQ(*image, *fresh.render(dense_frame(*(*frame)->volume, source->info()), s)) << "step " << t;
  }
  EXPECT_LT(rendered, 4u * 56 * 48) << "a coherent series re-casts fewer pixels than full frames";
}

// A 40×24×16 volume for GOVs of 3 steps: two regions change only at GOV starts (the steps after
// them never name them), one changes at every step, one only in the steps after GOV starts.
std::unique_ptr<v4d::VolumeSequence> changing_per_gov() {
  const v4d::Dims dims{40, 24, 16};
  v4d::VolumeInfo info;
  info.dims = dims;
  info.type = v4d::VoxelType::kU16;
  std::vector<v4d::Volume> steps;
  for (uint32_t t = 0; t < 10; ++t) {
    v4d::Volume v(dims, v4d::VoxelType::kU16);
    auto x = v.voxels<uint16_t>();
    const auto fill = [&](v4d::Dims lo, v4d::Dims hi, auto value) {
      for (uint32_t k = lo.z; k < hi.z; ++k)
        for (uint32_t j = lo.y; j < hi.y; ++j)
          for (uint32_t i = lo.x; i < hi.x; ++i) x[v.index(i, j, k)] = static_cast<uint16_t>(value(i, j, k));
    };
    const uint32_t gov = t / 3;  // GOV starts at 0, 3, 6, 9
    fill({2, 2, 2}, {9, 7, 6}, [&](uint32_t i, uint32_t j, uint32_t) { return 100 + 40 * gov + i + j; });
    fill({30, 13, 9}, {37, 22, 15}, [&](uint32_t i, uint32_t, uint32_t k) { return 300 + 25 * gov + i * k; });
    fill({18, 10, 6}, {26, 18, 14}, [&](uint32_t i, uint32_t j, uint32_t k) { return 1000 + (i * j + k * t) % 97; });
    fill({10, 14, 2}, {17, 21, 5}, [&](uint32_t, uint32_t, uint32_t) { return t % 3 == 1 ? 2005 : 2000; });
    steps.push_back(std::move(v));
  }
  auto input = v4d::InMemorySequence::create(info, std::move(steps));
  EXPECT_TRUE(input.ok());
  return std::move(*input);
}

// Each frame's volume is the reader's own reconstruction of its step, from the first step and
// after a seek into a GOV. A source rewrites only parts of its volumes: after a DLLO key frame,
// where the key frame differs from the step before it; after an MVD GOV start, the blocks that
// meet where the GOV start differs from the step before it.
template <class Reader>
void expect_volumes_are_the_readers(const std::vector<uint8_t>& bytes, BrickSource& source, const std::string& label) {
  auto reference = Reader::open(v4d::make_memory_source(std::vector<uint8_t>(bytes)));
  ASSERT_TRUE(reference.ok());
  for (const uint32_t first : {0u, 2u}) {
    ASSERT_TRUE(source.seek(first).ok());
    ASSERT_TRUE((*reference)->seek(first).ok());
    for (uint32_t t = first; t < 10; ++t) {
      auto frame = source.next();
      ASSERT_TRUE(frame.ok()) << frame.status().to_string();
      source.prefetch();
      ASSERT_TRUE((*reference)->next().ok());
      v4d::Volume expected;
      ASSERT_TRUE((*reference)->reconstruct(expected).ok());
      ASSERT_TRUE(*(*frame)->volume == expected) << label << ", step " << t << " after seek to " << first;
    }
  }
}

TEST(BrickSource, VolumesAreTheReadersReconstructionAcrossGovStarts) {
  auto input = changing_per_gov();
  for (const bool lookahead : {false, true}) {
    for (const uint8_t leaf_level : {uint8_t{2}, uint8_t{3}}) {
      dllo::EncoderOptions o;
      o.min_leaf_level = leaf_level;
      o.gov_length = 3;
      auto bytes = dllo::encode_to_memory(*input, o);
      ASSERT_TRUE(bytes.ok());
      auto source = dllo_source_over(*bytes, lookahead);
      expect_volumes_are_the_readers<dllo::Reader>(*bytes, *source, "dllo, leaf level " + std::to_string(leaf_level));
    }
    for (const double bound : {0.0, 40.0}) {
      mvd::EncoderOptions o;
      o.gov_length = 3;
      o.mode = bound > 0 ? mvd::ErrorMode::kMaxAbs : mvd::ErrorMode::kLossless;
      o.error_bound = bound;
      o.block = {8, 4, 8};  // not cubic
      auto bytes = mvd::encode_to_memory(*input, o);
      ASSERT_TRUE(bytes.ok());
      auto source = mvd_source_over(*bytes, lookahead);
      expect_volumes_are_the_readers<mvd::Reader>(*bytes, *source, "mvd, bound " + std::to_string(bound));
    }
  }
}

TEST(BrickSource, ApronClampsToTheVolume) {
  v4d::VolumeInfo info;
  info.dims = {4, 3, 2};
  v4d::Volume volume(info.dims, v4d::VoxelType::kU8);
  for (uint64_t i = 0; i < volume.voxel_count(); ++i) volume.voxels<uint8_t>()[i] = static_cast<uint8_t>(i);
  BrickFrame frame = dense_frame(volume, info);
  auto v = brick_voxels_with_apron(frame, {{0, 0, 0}, {1, 1, 1}}, 1);
  ASSERT_EQ(v.size(), 27u);
  EXPECT_EQ(v[0], 0);             // (−1, −1, −1) clamps to (0, 0, 0)
  EXPECT_EQ(v[13], 0);            // the voxel itself
  EXPECT_EQ(v[14], 1);            // (1, 0, 0)
  EXPECT_EQ(v[26], volume.index(1, 1, 1));
}

}  // namespace
}  // namespace render
