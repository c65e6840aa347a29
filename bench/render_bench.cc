// Renderer benchmarks (Google Benchmark): the regular ray-caster baseline and the block-wise
// reference ray-caster on one volume, and 4D playback with and without partial-image reuse.
//
// Volume: the vessels phantom (head-like, 12-bit in u16) at V4D_RENDER_SIZE (default 256 cubed),
// TF bench/tf/vessels-ct.json, 512x512, orthographic, shading on, 2 threads unless V4D_THREADS.
// bench/render_floors runs VTK's ray caster on the same volume and TF in the same run.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>

#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "render/brick_source.h"
#include "render/ray_caster.h"
#include "v4d/byte_source.h"
#include "v4d/phantom.h"

namespace {

uint32_t env_size(const char* name, uint32_t fallback) {
  const char* v = std::getenv(name);
  return v ? static_cast<uint32_t>(std::atoi(v)) : fallback;
}

render::RenderSettings settings() {
  render::RenderSettings s;
  s.camera.width = s.camera.height = 512;
  const char* tf = std::getenv("V4D_TF");
  auto parsed = render::read_transfer_function(tf ? tf : V4D_BENCH_TF);
  if (!parsed.ok()) std::abort();
  s.tf = *parsed;
  return s;
}

std::unique_ptr<v4d::VolumeSequence> vessels(uint32_t steps, double noise) {
  v4d::PhantomOptions o;
  const uint32_t n = env_size("V4D_RENDER_SIZE", 256);
  o.dims = {n, n, n};
  o.steps = steps;
  o.noise = noise;
  auto seq = v4d::make_phantom(o);
  if (!seq.ok()) std::abort();
  return std::move(*seq);
}

struct OneVolume {
  std::unique_ptr<v4d::VolumeSequence> seq = vessels(1, -1);
  v4d::Volume volume;
  OneVolume() {
    if (!seq->read_step(0, volume).ok()) std::abort();
  }
};

OneVolume& one_volume() {
  static OneVolume v;
  return v;
}

void BM_RenderRegular(benchmark::State& state) {
  auto& v = one_volume();
  const auto s = settings();
  render::RenderStats stats;
  for (auto _ : state) {
    auto image = render::render_regular(v.volume, v.seq->info(), s, &stats);
    benchmark::DoNotOptimize(image);
  }
  state.counters["samples"] = static_cast<double>(stats.samples);
  state.counters["shaded"] = static_cast<double>(stats.shaded_samples);
}
BENCHMARK(BM_RenderRegular)->Unit(benchmark::kMillisecond)->MinTime(2)->UseRealTime();

void BM_RenderBlockwise(benchmark::State& state) {
  auto& v = one_volume();
  const auto s = settings();
  const auto frame = render::dense_frame(v.volume, v.seq->info());
  render::RayCaster caster({static_cast<uint32_t>(state.range(0)), true, false, true});
  for (auto _ : state) {
    auto image = caster.render(frame, s);
    benchmark::DoNotOptimize(image);
  }
  state.counters["samples"] = static_cast<double>(caster.last_stats().samples);
}
BENCHMARK(BM_RenderBlockwise)->Arg(16)->Arg(32)->Unit(benchmark::kMillisecond)->MinTime(2)->UseRealTime();

// One playback cycle of an MVD file (1 % of full scale, noise-free vessels: high coherence):
// every step rendered with reuse (arg 1) or afresh (arg 0), time per step.
void BM_PlaybackMvd(benchmark::State& state) {
  static std::vector<uint8_t> bytes = [] {
    auto seq = vessels(8, 0);
    mvd::EncoderOptions o;
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = 41;
    return *mvd::encode_to_memory(*seq, o);
  }();
  const auto s = settings();
  for (auto _ : state) {
    auto reader = mvd::Reader::open(v4d::make_memory_source(bytes));
    if (!reader.ok()) std::abort();
    auto source = render::mvd_brick_source(std::move(*reader));
    render::RayCaster caster({16, true, state.range(0) != 0, true});
    for (uint32_t t = 0; t < source->step_count(); ++t) {
      auto frame = source->next();
      auto image = caster.render(**frame, s);
      benchmark::DoNotOptimize(image);
    }
  }
  state.SetItemsProcessed(state.iterations() * 8);
}
BENCHMARK(BM_PlaybackMvd)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(4)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
