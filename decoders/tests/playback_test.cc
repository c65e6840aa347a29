#include "render/playback.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "render/ray_caster.h"
#include "test_util.h"

namespace render {
namespace {

std::unique_ptr<BrickSource> phantom_source(v4d::PhantomKind kind, v4d::Dims dims, uint32_t steps, double noise) {
  return dense_brick_source(v4d::testing::make_test_phantom(kind, dims, steps, noise));
}

RenderSettings small_settings(const char* preset) {
  RenderSettings s;
  s.camera.width = 48;
  s.camera.height = 40;
  s.tf = *preset_transfer_function(preset, 0, 4095);
  return s;
}

// Records the calls playback makes, in order.
class RecordingRenderer final : public Renderer {
 public:
  explicit RecordingRenderer(bool lookahead) : lookahead_(lookahead) {}
  std::string_view name() const override { return "recording"; }
  bool wants_lookahead() const override { return lookahead_; }
  void expect_next(const BrickFrame& next) override { calls.push_back("expect " + std::to_string(next.step)); }
  v4d::Result<v4d::ImageRgbaF> render(const BrickFrame& frame, const RenderSettings&) override {
    calls.push_back("render " + std::to_string(frame.step));
    return v4d::ImageRgbaF(2, 2);
  }
  std::vector<std::string> calls;

 private:
  bool lookahead_;
};

std::vector<uint32_t> played_steps(BrickSource& source, Renderer& renderer, uint32_t first, uint32_t count) {
  std::vector<uint32_t> steps;
  const auto status = play(source, renderer, small_settings("grey"), first, count,
                           [&](const BrickFrame& frame, const v4d::ImageRgbaF&, const PlaybackTiming&) {
                             steps.push_back(frame.step);
                             return v4d::Status();
                           });
  EXPECT_TRUE(status.ok()) << status.to_string();
  return steps;
}

TEST(Playback, AnnouncesTheSecondStepBeforeTheFirstRendersWhenTheRendererAsks) {
  auto source = phantom_source(v4d::PhantomKind::kHeart, {16, 16, 8}, 5, 0);
  RecordingRenderer renderer(true);
  EXPECT_EQ(played_steps(*source, renderer, 1, 4), (std::vector<uint32_t>{1, 2, 3, 4}));
  EXPECT_EQ(renderer.calls, (std::vector<std::string>{"expect 2", "render 1", "render 2", "render 3", "render 4"}));
}

TEST(Playback, DoesNotLookAheadForOneStepOrARendererThatDoesNotAsk) {
  auto source = phantom_source(v4d::PhantomKind::kHeart, {16, 16, 8}, 3, 0);
  RecordingRenderer asking(true);
  EXPECT_EQ(played_steps(*source, asking, 2, 1), (std::vector<uint32_t>{2}));
  EXPECT_EQ(asking.calls, (std::vector<std::string>{"render 2"}));
  RecordingRenderer plain(false);
  EXPECT_EQ(played_steps(*source, plain, 0, 3), (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(plain.calls, (std::vector<std::string>{"render 0", "render 1", "render 2"}));
}

// A source whose decode fails at one step, as a damaged file's would.
class FailingSource final : public BrickSource {
 public:
  FailingSource(std::unique_ptr<BrickSource> inner, uint32_t failing_step) : inner_(std::move(inner)), failing_(failing_step) {}
  std::string_view format() const override { return inner_->format(); }
  const v4d::VolumeInfo& info() const override { return inner_->info(); }
  uint32_t step_count() const override { return inner_->step_count(); }
  v4d::Status seek(uint32_t t) override {
    at_ = t;
    return inner_->seek(t);
  }
  v4d::Result<const BrickFrame*> next() override {
    if (at_++ == failing_) return v4d::Status(v4d::ErrorCode::kCorrupt, "step record CRC-32 does not match");
    return inner_->next();
  }

 private:
  std::unique_ptr<BrickSource> inner_;
  uint32_t failing_, at_ = 0;
};

// Looking ahead must not lose the first step when the second cannot be decoded: the first is
// rendered and handed to the sink, then playback returns the second's error.
TEST(Playback, RendersTheFirstStepWhenTheLookAheadDecodeFails) {
  FailingSource source(phantom_source(v4d::PhantomKind::kHeart, {16, 16, 8}, 4, 0), 1);
  RecordingRenderer renderer(true);
  std::vector<uint32_t> steps;
  const auto status = play(source, renderer, small_settings("grey"), 0, 4,
                           [&](const BrickFrame& frame, const v4d::ImageRgbaF&, const PlaybackTiming&) {
                             steps.push_back(frame.step);
                             return v4d::Status();
                           });
  EXPECT_EQ(status.code(), v4d::ErrorCode::kCorrupt);
  EXPECT_EQ(steps, (std::vector<uint32_t>{0}));
  EXPECT_EQ(renderer.calls, (std::vector<std::string>{"render 0"}));
}

struct PlayedStats {
  std::vector<RenderStats> stats;
  float worst_reused = 0, worst_whole_rays = 0;
};

// Each step against the same step rendered afresh: reuse is bit-identical, and whole rays stop
// (ERT) within 1 − ert of where block-wise rendering does (spec/rendering.md).
PlayedStats play_and_compare(BrickSource& source, const RenderSettings& s, uint32_t block_edge) {
  RayCasterOptions options;
  options.block_edge = block_edge;
  RayCaster caster(options);
  PlayedStats out;
  const auto status = play(source, caster, s, 0, source.step_count(),
                           [&](const BrickFrame& frame, const v4d::ImageRgbaF& image, const PlaybackTiming&) {
                             out.stats.push_back(caster.last_stats());
                             RayCaster fresh(options);
                             auto expected = fresh.render(dense_frame(*frame.volume, *frame.info), s);
                             EXPECT_TRUE(expected.ok());
                             float& worst = caster.last_stats().whole_rays ? out.worst_whole_rays : out.worst_reused;
                             for (size_t i = 0; i < image.pixels.size(); ++i) {
                               worst = std::max(worst, std::abs(image.pixels[i] - expected->pixels[i]));
                             }
                             return v4d::Status();
                           });
  EXPECT_TRUE(status.ok()) << status.to_string();
  return out;
}

// Noise everywhere: the second step re-casts every ray, so the first frame keeps no partials
// either (it marches whole rays, as every later one does).
TEST(Playback, LowCoherenceFirstFrameMarchesWholeRays) {
  auto source = phantom_source(v4d::PhantomKind::kAbdomen, {40, 40, 20}, 3, -1);
  const PlayedStats played = play_and_compare(*source, small_settings("mri-soft"), 8);
  ASSERT_EQ(played.stats.size(), 3u);
  for (const RenderStats& stats : played.stats) {
    EXPECT_TRUE(stats.whole_rays);
    EXPECT_FALSE(stats.reused);
  }
  EXPECT_LE(played.worst_whole_rays, 1 - 0.99f + 1e-5f);
}

// A coherent series: the first frame keeps its partials and the second reuses them.
TEST(Playback, CoherentFirstFrameKeepsPartialsForTheNext) {
  auto source = phantom_source(v4d::PhantomKind::kVessels, {64, 64, 48}, 3, 0);
  const PlayedStats played = play_and_compare(*source, small_settings("vessels"), 8);
  ASSERT_EQ(played.stats.size(), 3u);
  EXPECT_FALSE(played.stats[0].whole_rays);
  EXPECT_TRUE(played.stats[1].reused);
  EXPECT_EQ(played.worst_reused, 0.0f);
}

// Every step is shown from one image (Renderer::render_view, the ray-caster's kept image): its
// memory is not allocated again per step, and each step's pixels are the ray-caster's render()
// of it. One render block of 32 holds the volume: then playback's look-ahead never has a frame
// march whole rays where render() keeps partials (equal only within rounding).
TEST(Playback, RendersEveryStepIntoOneImage) {
  auto source = phantom_source(v4d::PhantomKind::kVessels, {32, 32, 16}, 4, 0);
  const RayCasterOptions one_block{32, true, true};
  RayCaster caster(one_block), reference(one_block);
  const RenderSettings s = small_settings("vessels");
  std::vector<const float*> memory;
  const auto status = play(*source, caster, s, 0, 4, [&](const BrickFrame& frame, const v4d::ImageRgbaF& image, const PlaybackTiming&) {
    memory.push_back(image.pixels.data());
    auto expected = reference.render(frame, s);
    EXPECT_TRUE(expected.ok());
    EXPECT_TRUE(image == *expected) << "step " << frame.step;
    return v4d::Status();
  });
  ASSERT_TRUE(status.ok()) << status.to_string();
  ASSERT_EQ(memory.size(), 4u);
  for (const float* m : memory) EXPECT_EQ(m, memory[0]);
  // A renderer with only render() plays through the default render_view and render_into.
  RecordingRenderer plain(false);
  EXPECT_EQ(played_steps(*source, plain, 0, 2), (std::vector<uint32_t>{0, 1}));
}

}  // namespace
}  // namespace render
