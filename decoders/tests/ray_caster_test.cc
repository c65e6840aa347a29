#include "render/ray_caster.h"

#include <cmath>

#include <gtest/gtest.h>

#include "render/brick_source.h"
#include "render/playback.h"
#include "test_util.h"

namespace render {
namespace {

std::unique_ptr<v4d::VolumeSequence> phantom(v4d::PhantomKind kind, v4d::Dims dims, uint32_t steps) {
  return v4d::testing::make_test_phantom(kind, dims, steps);
}

RenderSettings settings_for(const char* preset, double lo, double hi, uint32_t size = 48) {
  RenderSettings s;
  s.camera.width = size;
  s.camera.height = size - 8;  // not square: catches swapped axes
  s.tf = *preset_transfer_function(preset, lo, hi);
  return s;
}

float max_channel_difference(const v4d::ImageRgbaF& a, const v4d::ImageRgbaF& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  float worst = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) worst = std::max(worst, std::abs(a.pixels[i] - b.pixels[i]));
  return worst;
}

double mean_alpha_weighted_brightness(const v4d::ImageRgbaF& image) {
  double sum = 0;
  for (size_t i = 0; i < image.pixels.size(); i += 4) sum += image.pixels[i] + image.pixels[i + 1] + image.pixels[i + 2];
  return sum / (image.pixels.size() / 4);
}

struct Case {
  v4d::PhantomKind kind;
  Projection projection;
  RenderMode mode;
  bool shading;
};

class BlockWiseEqualsMonolithic : public ::testing::TestWithParam<Case> {};

// spec/rendering.md §5: with ERT off, block-wise rendering (runs per render block, closed form in
// constant regions, partials composited) equals the monolithic regular ray-caster within rounding.
TEST_P(BlockWiseEqualsMonolithic, WithinRounding) {
  const Case c = GetParam();
  auto seq = phantom(c.kind, {40, 36, 24}, 1);
  v4d::Volume volume;
  ASSERT_TRUE(seq->read_step(0, volume).ok());
  RenderSettings s = settings_for("mri-soft", 0, 4095);
  s.camera.projection = c.projection;
  s.mode = c.mode;
  s.tf.shading.enabled = c.shading;
  s.ert_threshold = 1.0;
  RenderStats regular_stats;
  auto regular = render_regular(volume, seq->info(), s, &regular_stats);
  ASSERT_TRUE(regular.ok()) << regular.status().to_string();
  for (uint32_t edge : {8u, 16u, 32u}) {
    RayCaster caster({edge, true, true});
    auto blockwise = caster.render(dense_frame(volume, seq->info()), s);
    ASSERT_TRUE(blockwise.ok()) << blockwise.status().to_string();
    EXPECT_LE(max_channel_difference(*regular, *blockwise), 1e-5f) << "block edge " << edge;
  }
  EXPECT_GT(mean_alpha_weighted_brightness(*regular), 0.01) << "the image shows something";
  EXPECT_GT(regular_stats.samples, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BlockWiseEqualsMonolithic,
    ::testing::Values(Case{v4d::PhantomKind::kVessels, Projection::kOrthographic, RenderMode::kComposite, true},
                      Case{v4d::PhantomKind::kHeart, Projection::kOrthographic, RenderMode::kComposite, true},
                      Case{v4d::PhantomKind::kHeart, Projection::kPerspective, RenderMode::kComposite, false},
                      Case{v4d::PhantomKind::kAbdomen, Projection::kPerspective, RenderMode::kComposite, true},
                      Case{v4d::PhantomKind::kVessels, Projection::kOrthographic, RenderMode::kMip, false},
                      Case{v4d::PhantomKind::kAbdomen, Projection::kPerspective, RenderMode::kMip, false}));

// A cube of one value with constant opacity: the centre ray's alpha is 1 − (1 − α)^n in closed
// form (thesis eq. 3.6), and the closed form matches sample-by-sample compositing.
TEST(RayCaster, HomogeneousCubeCompositesInClosedForm) {
  v4d::VolumeInfo info;
  info.dims = {32, 32, 32};
  v4d::Volume volume(info.dims, v4d::VoxelType::kU16);
  for (auto& v : volume.voxels<uint16_t>()) v = 1000;
  RenderSettings s;
  s.camera.width = s.camera.height = 16;
  s.camera.azimuth = s.camera.elevation = 0;
  s.ert_threshold = 1.0;
  s.tf.colour = {{0, 1, 1, 1}};
  s.tf.opacity = {{0, 0.05}};
  s.tf.shading.enabled = false;
  RayCaster caster;
  auto image = caster.render(dense_frame(volume, info), s);
  ASSERT_TRUE(image.ok());
  EXPECT_GT(caster.last_stats().closed_form_runs, 0u);
  // The centre ray crosses y ∈ [−½, 31.5) at samples every ½: 64 samples; unit distance 1 voxel.
  const double alpha = 1 - std::pow(1 - 0.05, 0.5);
  const double expected = 1 - std::pow(1 - alpha, 64);
  EXPECT_NEAR(image->at(8, 8)[0], expected, 1e-5);
  auto regular = render_regular(volume, info, s);
  ASSERT_TRUE(regular.ok());
  EXPECT_LE(max_channel_difference(*image, *regular), 1e-5f);
}

TEST(RayCaster, TransparentVolumeShowsTheBackground) {
  v4d::VolumeInfo info;
  info.dims = {16, 16, 16};
  info.type = v4d::VoxelType::kU8;
  v4d::Volume volume(info.dims, v4d::VoxelType::kU8);
  RenderSettings s = settings_for("vessels", 0, 255, 16);
  s.background = {0.25, 0.5, 0.75};
  RayCaster caster;
  auto image = caster.render(dense_frame(volume, info), s);
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(caster.last_stats().samples, 0u) << "every cell is transparent: nothing sampled";
  for (uint32_t y = 0; y < image->height; ++y) {
    for (uint32_t x = 0; x < image->width; ++x) {
      EXPECT_FLOAT_EQ(image->at(x, y)[0], 0.25f);
      EXPECT_FLOAT_EQ(image->at(x, y)[2], 0.75f);
    }
  }
}

TEST(RayCaster, SameImageForAnyThreadCount) {
  auto seq = phantom(v4d::PhantomKind::kAbdomen, {48, 40, 20}, 1);
  v4d::Volume volume;
  ASSERT_TRUE(seq->read_step(0, volume).ok());
  RenderSettings s = settings_for("mri-soft", 0, 4095, 70);
  v4d::ThreadPool one(1), two(2), three(3);
  std::vector<v4d::ImageRgbaF> images;
  for (v4d::ThreadPool* pool : {&one, &two, &three}) {
    s.pool = pool;
    RayCaster caster;
    auto image = caster.render(dense_frame(volume, seq->info()), s);
    ASSERT_TRUE(image.ok());
    images.push_back(*image);
    auto regular = render_regular(volume, seq->info(), s);
    ASSERT_TRUE(regular.ok());
    images.push_back(*regular);
  }
  EXPECT_EQ(images[0], images[2]);
  EXPECT_EQ(images[0], images[4]);
  EXPECT_EQ(images[1], images[3]);
  EXPECT_EQ(images[1], images[5]);
}

// The regular ray-caster marches four pixels at once in SSE lanes (packet_march.h): every pixel
// and every count must be exactly what marching its ray alone gives, for any voxel type, both
// projections, shading on and off, rays that miss the volume and an image width that leaves a
// remainder of single rays. Both builds of the kernel (AVX2, SSE2) are held to it.
TEST(RayCaster, PacketLanesEqualRayByRay) {
  const struct {
    v4d::PhantomKind kind;
    v4d::VoxelType type;
  } inputs[] = {{v4d::PhantomKind::kVessels, v4d::VoxelType::kU16},
                {v4d::PhantomKind::kHeart, v4d::VoxelType::kU8},
                {v4d::PhantomKind::kAbdomen, v4d::VoxelType::kF32}};
  for (const auto& in : inputs) {
    v4d::PhantomOptions o;
    o.kind = in.kind;
    o.type = in.type;
    o.dims = {44, 38, 26};
    o.steps = 1;
    auto seq = v4d::make_phantom(o);
    ASSERT_TRUE(seq.ok());
    v4d::Volume volume;
    ASSERT_TRUE((*seq)->read_step(0, volume).ok());
    const double hi = in.type == v4d::VoxelType::kU8 ? 255 : (in.type == v4d::VoxelType::kF32 ? 1 : 4095);
    for (const Projection projection : {Projection::kOrthographic, Projection::kPerspective}) {
      for (const bool shading : {true, false}) {
        for (const double zoom : {1.0, 1.6}) {  // zoomed in, some tiles hold no volume at all
          RenderSettings s = settings_for("ct-bone", 0, hi, 67);
          s.camera.projection = projection;
          s.camera.zoom = zoom;
          s.tf.shading.enabled = shading;
          RayCasterOptions alone = regular_ray_caster_options();
          alone.packets = false;
          RayCaster single(alone);
          auto b = single.render(dense_frame(volume, (*seq)->info()), s);
          ASSERT_TRUE(b.ok());
          for (const bool wide : {true, false}) {  // the kernel's AVX2 build (where the CPU has it), then SSE2
            RayCasterOptions lanes = regular_ray_caster_options();
            lanes.wide_vectors = wide;
            RayCaster packed(lanes);
            auto a = packed.render(dense_frame(volume, (*seq)->info()), s);
            ASSERT_TRUE(a.ok());
            SCOPED_TRACE(testing::Message() << v4d::phantom_kind_name(in.kind) << (projection == Projection::kPerspective ? " perspective" : " ortho")
                                            << (shading ? " shaded" : " unshaded") << " zoom " << zoom << (wide ? " wide" : " sse2"));
            EXPECT_EQ(*a, *b);
            EXPECT_GT(packed.last_stats().samples, 0u);
            EXPECT_EQ(packed.last_stats().samples, single.last_stats().samples);
            EXPECT_EQ(packed.last_stats().shaded_samples, single.last_stats().shaded_samples);
          }
        }
      }
    }
  }
}

// With ERT on, block-wise rendering may finish the brick it is in: at most 1 − threshold apart.
TEST(RayCaster, EarlyRayTerminationStaysWithinItsBound) {
  auto seq = phantom(v4d::PhantomKind::kHeart, {40, 40, 24}, 1);
  v4d::Volume volume;
  ASSERT_TRUE(seq->read_step(0, volume).ok());
  RenderSettings s = settings_for("ct-bone", 0, 2000);
  s.ert_threshold = 0.9;
  RayCaster caster;
  auto blockwise = caster.render(dense_frame(volume, seq->info()), s);
  auto regular = render_regular(volume, seq->info(), s);
  ASSERT_TRUE(blockwise.ok() && regular.ok());
  EXPECT_LE(max_channel_difference(*regular, *blockwise), 0.1f + 1e-5f);
}

// The regular baseline plays a series into one image: each step's pixels are render_regular's,
// in the same memory.
TEST(RayCaster, RegularRayCasterRendersEveryStepIntoOneImage) {
  auto seq = phantom(v4d::PhantomKind::kVessels, {32, 32, 16}, 3);
  const RenderSettings s = settings_for("vessels", 0, 4095);
  RegularRayCaster regular;
  v4d::ImageRgbaF image;
  const float* memory = nullptr;
  for (uint32_t t = 0; t < 3; ++t) {
    v4d::Volume volume;
    ASSERT_TRUE(seq->read_step(t, volume).ok());
    RenderStats stats;
    ASSERT_TRUE(regular.render_into(volume, seq->info(), s, image, &stats).ok());
    auto alone = render_regular(volume, seq->info(), s);
    ASSERT_TRUE(alone.ok());
    EXPECT_TRUE(image == *alone) << "step " << t;
    EXPECT_GT(stats.samples, 0u);
    if (t == 0) memory = image.pixels.data();
    EXPECT_EQ(image.pixels.data(), memory);
  }
}

// Played as a Renderer (v4d render --regular), the baseline reads each step beside the last
// one's render from a dense source that compares no steps: every frame says all changed, and each
// image is render_regular's of its step, whatever the frame before.
TEST(RayCaster, RegularRayCasterPlaysASeriesFromASourceThatComparesNoSteps) {
  const RenderSettings s = settings_for("vessels", 0, 4095);
  auto steps = phantom(v4d::PhantomKind::kVessels, {32, 32, 16}, 4);
  auto source = dense_brick_source(phantom(v4d::PhantomKind::kVessels, {32, 32, 16}, 4), /*compare_steps=*/false);
  RegularRayCaster regular;
  uint32_t played = 0;
  ASSERT_TRUE(play(*source, regular, s, 0, 4, [&](const BrickFrame& frame, const v4d::ImageRgbaF& image, const PlaybackTiming&) {
                EXPECT_TRUE(frame.all_changed) << "step " << frame.step;
                v4d::Volume volume;
                EXPECT_TRUE(steps->read_step(frame.step, volume).ok());
                auto alone = render_regular(volume, steps->info(), s);
                EXPECT_TRUE(alone.ok() && image == *alone) << "step " << frame.step;
                EXPECT_GT(regular.last_stats().samples, 0u);
                ++played;
                return v4d::Status();
              }).ok());
  EXPECT_EQ(played, 4u);
}

// 4D playback: reusing the partials of unchanged blocks gives the very same image as rendering
// each frame afresh, and renders fewer pixels on a coherent series. Where too much changed the
// renderer marches whole rays instead, equal within rounding.
struct PlaybackCount {
  uint64_t reused_frames = 0, whole_ray_frames = 0, pixels = 0, fresh_pixels = 0;
  uint64_t later_samples = 0, fresh_later_samples = 0;  // of the frames after the first
};

PlaybackCount expect_reuse_equals_fresh(BrickSource& source, const RenderSettings& s, double reuse_limit = 1.0) {
  RayCaster playing({32, true, true, true, reuse_limit});
  PlaybackCount count;
  for (uint32_t t = 0; t < source.step_count(); ++t) {
    auto frame = source.next();
    EXPECT_TRUE(frame.ok()) << frame.status().to_string();
    if (!frame.ok()) return count;
    auto played = playing.render(**frame, s);
    EXPECT_TRUE(played.ok()) << played.status().to_string();
    const RenderStats stats = playing.last_stats();
    if (t > 0) {
      EXPECT_TRUE(stats.reused || stats.whole_rays) << "step " << t;
    }
    count.reused_frames += stats.reused;
    count.whole_ray_frames += stats.whole_rays;
    count.pixels += stats.pixels_rendered;
    RayCaster fresh({32, true, true});  // the playing caster's blocks
    auto expected = fresh.render(dense_frame(*(*frame)->volume, source.info()), s);
    EXPECT_TRUE(expected.ok());
    count.fresh_pixels += fresh.last_stats().pixels_rendered;
    if (t > 0) count.later_samples += stats.samples, count.fresh_later_samples += fresh.last_stats().samples;
    if (stats.whole_rays) {
      EXPECT_LE(max_channel_difference(*played, *expected), 1e-5f) << "step " << t;
    } else {
      EXPECT_EQ(*played, *expected) << "step " << t;
    }
  }
  return count;
}

std::unique_ptr<v4d::VolumeSequence> quiet_phantom(v4d::PhantomKind kind, v4d::Dims dims, uint32_t steps) {
  return v4d::testing::make_test_phantom(kind, dims, steps, 0);
}

TEST(RayCaster, ReuseEqualsFreshRenderOnCoherentVessels) {
  auto source = dense_brick_source(quiet_phantom(v4d::PhantomKind::kVessels, {48, 48, 32}, 5));
  RenderSettings s = settings_for("vessels", 0, 4095, 64);
  const PlaybackCount count = expect_reuse_equals_fresh(*source, s);
  EXPECT_EQ(count.reused_frames, 4u);
  EXPECT_LT(count.pixels, count.fresh_pixels * 3 / 4);
  // And samples again only the segments a region meets: under a quarter of the fresh frames'
  // samples (23 %; 32 % with every segment of the pixels cast again sampled).
  EXPECT_LT(count.later_samples * 4, count.fresh_later_samples);
}

// A ball that swells and shrinks: the rays through its rim cross more render blocks with
// something in them from step to step and then fewer, so the lists of kept segments that reuse
// rewrites grow out of their rooms, move to the ends of their tiles' memory and are moved
// together again when the rooms left empty outgrow them (TileCache in ray_caster.cc). Every frame
// must still equal one rendered afresh.
TEST(RayCaster, ReuseEqualsFreshRenderAsKeptListsGrowAndShrink) {
  v4d::VolumeInfo info;
  info.dims = {40, 40, 40};
  std::vector<v4d::Volume> steps;
  for (const double radius : {5.0, 8.0, 11.0, 14.0, 17.0, 14.0, 11.0, 8.0, 5.0, 9.0, 13.0, 17.0, 12.0, 7.0}) {
    v4d::Volume volume(info.dims, v4d::VoxelType::kU16);
    for (uint32_t z = 0; z < 40; ++z)
      for (uint32_t y = 0; y < 40; ++y)
        for (uint32_t x = 0; x < 40; ++x) {
          const double d = std::sqrt((x - 19.5) * (x - 19.5) + (y - 19.5) * (y - 19.5) + (z - 19.5) * (z - 19.5));
          volume.voxels<uint16_t>()[volume.index(x, y, z)] = d < radius ? static_cast<uint16_t>(1500 + 40 * (radius - d)) : 0;
        }
    steps.push_back(std::move(volume));
  }
  auto sequence = v4d::InMemorySequence::create(info, std::move(steps));
  ASSERT_TRUE(sequence.ok());
  auto source = dense_brick_source(std::move(*sequence));
  RenderSettings s = settings_for("grey", 0, 4095, 72);
  s.camera.azimuth = 35, s.camera.elevation = 25;
  RayCaster playing({8, true, true, true, 1.0});
  for (uint32_t t = 0; t < source->step_count(); ++t) {
    auto frame = source->next();
    ASSERT_TRUE(frame.ok()) << frame.status().to_string();
    auto played = playing.render(**frame, s);
    ASSERT_TRUE(played.ok());
    if (t > 0) {
      EXPECT_TRUE(playing.last_stats().reused) << "step " << t;
    }
    RayCaster fresh({8, true, true});
    auto expected = fresh.render(dense_frame(*(*frame)->volume, info), s);
    ASSERT_TRUE(expected.ok());
    EXPECT_EQ(*played, *expected) << "step " << t;
  }
}

// Reuse casts again only the segments that pass near a changed voxel, or through a cell whose
// class or closed-form value changed. With τ > 0 a cell composites at its mean: one changed voxel
// in a corner changes the whole cell, far beyond the stencil's reach of it, and every ray through
// the cell must be cast again there.
TEST(RayCaster, ReuseCastsAgainACellWhoseClosedFormValueChanged) {
  v4d::VolumeInfo info;
  info.dims = {32, 32, 32};
  v4d::Volume first(info.dims, v4d::VoxelType::kU16);
  auto voxels = first.voxels<uint16_t>();
  for (size_t i = 0; i < voxels.size(); ++i) voxels[i] = static_cast<uint16_t>(1000 + (i * 7) % 5);
  v4d::Volume second = first;
  second.voxels<uint16_t>()[second.index(8, 8, 8)] += 60;
  RenderSettings s = settings_for("grey", 0, 2000, 48);
  s.tau = 1e4;
  for (const uint32_t edge : {8u, 16u, 24u, 32u}) {
    RayCaster playing({edge, true, true, true, 1.0});
    ASSERT_TRUE(playing.render(dense_frame(first, info), s).ok());
    BrickFrame next = dense_frame(second, info);
    next.all_changed = false;
    next.changed = {VoxelBox{{8, 8, 8}, {1, 1, 1}}};
    auto played = playing.render(next, s);
    ASSERT_TRUE(played.ok());
    EXPECT_TRUE(playing.last_stats().reused);
    RayCaster fresh({edge, true, true});
    auto expected = fresh.render(dense_frame(second, info), s);
    ASSERT_TRUE(expected.ok());
    EXPECT_EQ(*played, *expected) << "edge " << edge;
  }
}

// Reuse walks each ray's render blocks face to face; every direction (rays along an axis, rays
// stepping backwards on all three, perspective rays fanning out) and partial blocks at the far
// faces must find the blocks the dirty regions were given to, or a kept partial would go stale.
TEST(RayCaster, ReuseEqualsFreshRenderFromEveryDirection) {
  struct View {
    double azimuth, elevation;
    Projection projection;
  };
  for (const View view : {View{0, 0, Projection::kOrthographic}, View{90, 0, Projection::kOrthographic},
                          View{0, 90, Projection::kOrthographic}, View{215, -35, Projection::kOrthographic},
                          View{140, 50, Projection::kPerspective}, View{-20, -70, Projection::kPerspective}}) {
    for (uint32_t edge : {8u, 24u}) {
      auto source = dense_brick_source(quiet_phantom(v4d::PhantomKind::kVessels, {52, 44, 36}, 3));
      RenderSettings s = settings_for("vessels", 0, 4095, 40);
      s.camera.azimuth = view.azimuth;
      s.camera.elevation = view.elevation;
      s.camera.projection = view.projection;
      RayCaster playing({edge, true, true, true, 1.0});
      for (uint32_t t = 0; t < 3; ++t) {
        auto frame = source->next();
        ASSERT_TRUE(frame.ok());
        auto played = playing.render(**frame, s);
        ASSERT_TRUE(played.ok());
        if (t > 0) {
          EXPECT_TRUE(playing.last_stats().reused);
        }
        RayCaster fresh({edge, true, true});
        auto expected = fresh.render(dense_frame(*(*frame)->volume, source->info()), s);
        ASSERT_TRUE(expected.ok());
        EXPECT_EQ(*played, *expected) << "azimuth " << view.azimuth << " elevation " << view.elevation << " edge " << edge
                                      << " step " << t;
      }
    }
  }
}

TEST(RayCaster, ReuseEqualsFreshRenderForMip) {
  auto source = dense_brick_source(quiet_phantom(v4d::PhantomKind::kHeart, {40, 40, 24}, 4));
  RenderSettings s = settings_for("grey", 0, 4095, 40);
  s.mode = RenderMode::kMip;
  const PlaybackCount count = expect_reuse_equals_fresh(*source, s);
  EXPECT_EQ(count.reused_frames + count.whole_ray_frames, 3u);
}

// The block-wise renderer casts four neighbouring pixels that must be cast again as one packet:
// every frame of a playback (the first, whole; the later ones, reusing kept partials; whole-ray
// fallbacks) is bit-identical to casting them one by one, and so are the counts, with either
// build of the kernel.
TEST(RayCaster, BlockWisePacketsEqualPixelByPixel) {
  const struct {
    v4d::PhantomKind kind;
    bool quiet;  // noise-free: constant cells, composited in closed form
    const char* tf;
    uint32_t block;
    double reuse_limit;
    double tau;  // > 0: adaptive, cells of low variance composited in closed form
  } cases[] = {{v4d::PhantomKind::kVessels, true, "vessels", 16, 1.0, 0},
               {v4d::PhantomKind::kHeart, true, "ct-bone", 8, 1.0, 5000},
               {v4d::PhantomKind::kHeart, false, "ct-bone", 32, 1.0, 0},
               {v4d::PhantomKind::kAbdomen, false, "mri-soft", 16, RayCasterOptions{}.reuse_limit, 0}};
  for (const auto& c : cases) {
    for (const Projection projection : {Projection::kOrthographic, Projection::kPerspective}) {
      SCOPED_TRACE(testing::Message() << v4d::phantom_kind_name(c.kind) << (c.quiet ? " quiet" : " noisy") << " block " << c.block
                                      << (projection == Projection::kPerspective ? " perspective" : " ortho"));
      const v4d::Dims dims{46, 42, 26};
      auto packed_source = dense_brick_source(c.quiet ? quiet_phantom(c.kind, dims, 4) : phantom(c.kind, dims, 4));
      auto single_source = dense_brick_source(c.quiet ? quiet_phantom(c.kind, dims, 4) : phantom(c.kind, dims, 4));
      auto narrow_source = dense_brick_source(c.quiet ? quiet_phantom(c.kind, dims, 4) : phantom(c.kind, dims, 4));
      RenderSettings s = settings_for(c.tf, 0, 4095, 71);
      s.camera.projection = projection;
      s.tau = c.tau;
      RayCasterOptions lanes;
      lanes.block_edge = c.block;
      lanes.reuse_limit = c.reuse_limit;
      RayCasterOptions alone = lanes, narrow = lanes;
      alone.packets = false;
      narrow.wide_vectors = false;  // the kernel's SSE2 build; `lanes` runs AVX2 where the CPU has it
      RayCaster packed(lanes), single(alone), narrow_packed(narrow);
      uint64_t closed_form_runs = 0, reused = 0;
      for (uint32_t t = 0; t < 4; ++t) {
        auto a_frame = packed_source->next();
        auto b_frame = single_source->next();
        auto c_frame = narrow_source->next();
        ASSERT_TRUE(a_frame.ok() && b_frame.ok() && c_frame.ok());
        auto a = packed.render(**a_frame, s);
        auto b = single.render(**b_frame, s);
        auto n = narrow_packed.render(**c_frame, s);
        ASSERT_TRUE(a.ok() && b.ok() && n.ok());
        EXPECT_EQ(*a, *b) << "step " << t;
        EXPECT_EQ(*n, *b) << "step " << t;
        const RenderStats& x = packed.last_stats();
        const RenderStats& y = single.last_stats();
        EXPECT_EQ(narrow_packed.last_stats().samples, y.samples) << "step " << t;
        EXPECT_EQ(narrow_packed.last_stats().pixels_rendered, y.pixels_rendered) << "step " << t;
        EXPECT_EQ(x.samples, y.samples) << "step " << t;
        EXPECT_EQ(x.shaded_samples, y.shaded_samples) << "step " << t;
        EXPECT_EQ(x.closed_form_runs, y.closed_form_runs) << "step " << t;
        EXPECT_EQ(x.pixels_rendered, y.pixels_rendered) << "step " << t;
        EXPECT_EQ(x.reused, y.reused) << "step " << t;
        closed_form_runs += x.closed_form_runs;
        reused += x.reused;
      }
      if (c.tau > 0) {
        EXPECT_GT(closed_form_runs, 0u);
      }
      if (c.quiet) {
        EXPECT_GT(reused, 0u);
      }
    }
  }
}

// Noise everywhere changes every ray: reuse would lose, so the renderer marches whole rays.
// Noise changes every voxel of the abdomen, and every voxel inside the vessels phantom's head
// (whose background stays 0): there the changes hug the head, whose rays are fewer than
// reuse_limit of the volume's pixels, yet every segment of theirs would be sampled again. Both
// fall back to whole rays. ERT off: whole rays then equal block-wise rays within rounding (with
// it, they stop at other samples, within its bound).
TEST(RayCaster, LowCoherenceFallsBackToWholeRays) {
  for (const v4d::PhantomKind kind : {v4d::PhantomKind::kAbdomen, v4d::PhantomKind::kVessels}) {
    auto source = dense_brick_source(phantom(kind, {96, 96, 48}, 4));
    RenderSettings s = settings_for("mri-soft", 0, 4095, 48);
    s.ert_threshold = 1.0;
    const PlaybackCount count = expect_reuse_equals_fresh(*source, s, RayCasterOptions{}.reuse_limit);
    EXPECT_EQ(count.whole_ray_frames, 3u) << int(kind);
    EXPECT_EQ(count.reused_frames, 0u) << int(kind);
  }
}

TEST(RayCaster, ChangedSettingsInvalidateTheKeptPartials) {
  auto seq = phantom(v4d::PhantomKind::kHeart, {32, 32, 16}, 2);
  v4d::Volume a, b;
  ASSERT_TRUE(seq->read_step(0, a).ok());
  RenderSettings s = settings_for("ct-bone", 0, 2000, 32);
  RayCaster caster;
  BrickFrame frame = dense_frame(a, seq->info());
  ASSERT_TRUE(caster.render(frame, s).ok());
  frame.all_changed = false;
  frame.changed.clear();
  ASSERT_TRUE(caster.render(frame, s).ok());
  EXPECT_TRUE(caster.last_stats().reused);
  EXPECT_EQ(caster.last_stats().pixels_rendered, 0u) << "nothing changed: nothing re-cast";
  s.camera.azimuth += 5;
  ASSERT_TRUE(caster.render(frame, s).ok());
  EXPECT_FALSE(caster.last_stats().reused);
  s.tf.opacity.back()[1] = 0.5;
  ASSERT_TRUE(caster.render(frame, s).ok());
  EXPECT_FALSE(caster.last_stats().reused);
}

// Gradients are computed only where a frame samples: a TF that shows more of the same volume
// must compute the rest before it samples there, and equal a render from scratch.
TEST(RayCaster, ATransferFunctionThatShowsMoreComputesTheGradientsItReads) {
  auto seq = quiet_phantom(v4d::PhantomKind::kVessels, {44, 40, 28}, 1);
  v4d::Volume volume;
  ASSERT_TRUE(seq->read_step(0, volume).ok());
  BrickFrame frame = dense_frame(volume, seq->info());
  RayCaster caster;
  const RenderSettings narrow = settings_for("vessels", 2400, 4095, 40);
  ASSERT_TRUE(caster.render(frame, narrow).ok());
  frame.all_changed = false;  // the same voxels: the kept grid and gradients stay
  frame.changed.clear();
  for (const char* preset : {"vessels", "mri-soft"}) {
    const RenderSettings wide = settings_for(preset, 0, 4095, 40);
    auto shown = caster.render(frame, wide);
    ASSERT_TRUE(shown.ok());
    RayCaster fresh;
    auto expected = fresh.render(dense_frame(volume, seq->info()), wide);
    ASSERT_TRUE(expected.ok());
    EXPECT_EQ(*shown, *expected) << preset;
    EXPECT_GT(mean_alpha_weighted_brightness(*shown), mean_alpha_weighted_brightness(*caster.render(frame, narrow))) << preset;
  }
}

// A caster takes the TF and specular tables of its last render again (ray_caster.cc, Lookups):
// only where the TF and the sample distance are the same. Each change below alters the image, and
// the caster that rendered the frame before must give what a fresh one gives.
TEST(RayCaster, TakesItsLookupTablesAgainOnlyForTheSameTransferFunctionAndSampleDistance) {
  auto seq = quiet_phantom(v4d::PhantomKind::kVessels, {40, 36, 24}, 1);
  v4d::Volume volume;
  ASSERT_TRUE(seq->read_step(0, volume).ok());
  const BrickFrame frame = dense_frame(volume, seq->info());
  RayCaster caster;
  RenderSettings s = settings_for("vessels", 0, 4095, 40);
  auto before = caster.render(frame, s);
  ASSERT_TRUE(before.ok());
  RenderSettings shinier = s, thicker = s, sparser = s;
  shinier.tf.shading.shininess = 3;
  thicker.tf.unit_distance = 0.25;
  sparser.camera.sample_distance = 2 * *std::min_element(frame.info->spacing.begin(), frame.info->spacing.end());
  for (const RenderSettings* changed : {&shinier, &thicker, &sparser, &s}) {
    auto image = caster.render(frame, *changed);
    ASSERT_TRUE(image.ok());
    RayCaster fresh;
    auto expected = fresh.render(frame, *changed);
    ASSERT_TRUE(expected.ok());
    EXPECT_EQ(*image, *expected);
    if (changed != &s) {
      EXPECT_GT(max_channel_difference(*image, *before), 1e-3f) << "the change shows";
    }
  }
}

TEST(RayCaster, RejectsAFrameThatDoesNotMatchItsInfo) {
  v4d::VolumeInfo info;
  info.dims = {8, 8, 8};
  v4d::Volume volume({8, 8, 4}, v4d::VoxelType::kU16);
  RayCaster caster;
  auto image = caster.render(dense_frame(volume, info), settings_for("grey", 0, 1));
  EXPECT_FALSE(image.ok());
  RayCaster bad_edge({12, true, true, true});
  v4d::Volume ok_volume(info.dims, v4d::VoxelType::kU16);
  EXPECT_FALSE(bad_edge.render(dense_frame(ok_volume, info), settings_for("grey", 0, 1)).ok());
}

}  // namespace
}  // namespace render

namespace render {
namespace {

// Adaptive rendering: τ = 0 is the exact image; a τ above the data's local variance composites
// those regions at their mean in closed form — fewer samples, a bounded change of the image.
TEST(RayCaster, AdaptiveToleranceTradesSamplesForExactness) {
  auto seq = phantom(v4d::PhantomKind::kAbdomen, {48, 48, 24}, 1);
  v4d::Volume volume;
  ASSERT_TRUE(seq->read_step(0, volume).ok());
  RenderSettings s = settings_for("mri-soft", 0, 4095, 48);
  const BrickFrame frame = dense_frame(volume, seq->info());
  RayCaster exact, zero, adaptive;
  auto reference = exact.render(frame, s);
  s.tau = 0;
  auto same = zero.render(frame, s);
  ASSERT_TRUE(reference.ok() && same.ok());
  EXPECT_EQ(*reference, *same);
  s.tau = 1e5;  // above the variance of the abdomen's noise (σ ≈ 0.03 · 4095 ≈ 120) and texture
  auto approx = adaptive.render(frame, s);
  ASSERT_TRUE(approx.ok());
  EXPECT_LT(adaptive.last_stats().samples, exact.last_stats().samples);
  EXPECT_GT(adaptive.last_stats().closed_form_runs, exact.last_stats().closed_form_runs);
  EXPECT_GT(max_channel_difference(*reference, *approx), 0.0f)
      << adaptive.last_stats().samples << " vs " << exact.last_stats().samples << " samples, runs "
      << adaptive.last_stats().closed_form_runs << " vs " << exact.last_stats().closed_form_runs;
  EXPECT_LT(max_channel_difference(*reference, *approx), 0.5f);
  s.tau = -1;
  EXPECT_FALSE(adaptive.render(frame, s).ok());
}

}  // namespace
}  // namespace render

namespace render {
namespace {

// Fusing a volume with itself, half and half, is the volume alone; fusing two volumes shows both.
TEST(RayCaster, FusionMixesTwoRegisteredVolumes) {
  auto heart = phantom(v4d::PhantomKind::kHeart, {40, 40, 24}, 1);
  auto vessels = phantom(v4d::PhantomKind::kVessels, {40, 40, 24}, 1);
  v4d::Volume a, b;
  ASSERT_TRUE(heart->read_step(0, a).ok());
  ASSERT_TRUE(vessels->read_step(0, b).ok());
  RenderSettings s = settings_for("mri-soft", 0, 4095, 48);
  s.ert_threshold = 1.0;
  auto alone = render_regular(a, heart->info(), s);
  Fusion self;
  self.second_tf = s.tf;
  auto fused_self = render_fused(a, a, heart->info(), s, self);
  ASSERT_TRUE(alone.ok() && fused_self.ok()) << fused_self.status().to_string();
  EXPECT_LE(max_channel_difference(*alone, *fused_self), 1e-5f);

  // Heart in red, vessels in green: the fused image has both hues; weights (1, 0) give the heart.
  Fusion two;
  two.second_tf = s.tf;
  for (auto& c : s.tf.colour) c = {c[0], 1, 0, 0};
  for (auto& c : two.second_tf.colour) c = {c[0], 0, 1, 0};
  auto red = render_regular(a, heart->info(), s);
  auto mixed = render_fused(a, b, heart->info(), s, two);
  ASSERT_TRUE(red.ok() && mixed.ok());
  double r = 0, g = 0;
  for (size_t i = 0; i < mixed->pixels.size(); i += 4) r += mixed->pixels[i], g += mixed->pixels[i + 1];
  EXPECT_GT(r, 1.0);
  EXPECT_GT(g, 1.0);
  two.first_weight = {{0, 1}};
  two.second_weight = {{0, 0}};
  auto only_first = render_fused(a, b, heart->info(), s, two);
  ASSERT_TRUE(only_first.ok());
  EXPECT_LE(max_channel_difference(*red, *only_first), 1e-5f);

  v4d::Volume small({8, 8, 8}, v4d::VoxelType::kU16);
  EXPECT_FALSE(render_fused(a, small, heart->info(), s, two).ok());
  two.first_weight = {{0, 2}};
  EXPECT_FALSE(render_fused(a, b, heart->info(), s, two).ok());
}

}  // namespace
}  // namespace render
