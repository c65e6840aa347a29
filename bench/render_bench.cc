// Renderer benchmarks (Google Benchmark): the regular ray-caster baseline and the block-wise
// reference ray-caster on one volume; compositing (runs of one value sample by sample against the
// closed form, and a frame composited from its kept partial images alone); 4D playback with and
// without partial-image reuse.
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
#include "v4d/volume_sequence.h"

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

std::unique_ptr<v4d::VolumeSequence> phantom(uint32_t steps, double noise) {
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
  std::unique_ptr<v4d::VolumeSequence> seq;
  v4d::Volume volume;
  explicit OneVolume(std::unique_ptr<v4d::VolumeSequence> s = phantom(1, -1)) : seq(std::move(s)) {
    if (!seq->read_step(0, volume).ok()) std::abort();
  }
};

OneVolume& one_volume() {
  static OneVolume v;
  return v;
}

// Cubes of 32³ voxels of one value each (1300 or 2000: faint tissue under the TF, so rays run
// deep), as homogeneous KeyBlocks decode: where compositing in closed form pays.
OneVolume& piecewise_constant_volume() {
  static OneVolume v{[] {
    const uint32_t n = env_size("V4D_RENDER_SIZE", 256);
    v4d::VolumeInfo info;
    info.dims = {n, n, n};
    info.type = v4d::VoxelType::kU16;
    v4d::Volume volume(info.dims, info.type);
    auto voxels = volume.voxels<uint16_t>();
    for (uint32_t z = 0; z < n; ++z) {
      for (uint32_t y = 0; y < n; ++y) {
        for (uint32_t x = 0; x < n; ++x) {
          voxels[(size_t{z} * n + y) * n + x] = ((x / 32 + y / 32 + z / 32) % 2) ? 2000 : 1300;
        }
      }
    }
    std::vector<v4d::Volume> steps;
    steps.push_back(std::move(volume));
    auto seq = v4d::InMemorySequence::create(info, std::move(steps));
    if (!seq.ok()) std::abort();
    return std::unique_ptr<v4d::VolumeSequence>(std::move(*seq));
  }()};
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

// Compositing runs through regions of one value sample by sample (arg 0) or in closed form (arg
// 1, thesis eq. 3.5, 3.6), block-wise with 16³ render blocks.
void BM_Compositing(benchmark::State& state) {
  auto& v = piecewise_constant_volume();
  const auto s = settings();
  const auto frame = render::dense_frame(v.volume, v.seq->info());
  render::RayCaster caster({16, true, false, state.range(0) != 0});
  for (auto _ : state) {
    auto image = caster.render(frame, s);
    benchmark::DoNotOptimize(image);
  }
  state.counters["closed_form_runs"] = static_cast<double>(caster.last_stats().closed_form_runs);
  state.counters["samples"] = static_cast<double>(caster.last_stats().samples);
}
BENCHMARK(BM_Compositing)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2)->UseRealTime();

// A frame in which nothing changed, view and TF fixed: the image is the kept partial images of
// the render blocks composited front to back (thesis eq. 2.7), no ray cast again.
void BM_CompositeKeptPartials(benchmark::State& state) {
  auto& v = one_volume();
  const auto s = settings();
  const auto first = render::dense_frame(v.volume, v.seq->info());
  auto unchanged = first;
  unchanged.all_changed = false;
  unchanged.changed.clear();
  render::RayCaster caster({16, true, true, true});
  if (!caster.render(first, s).ok()) std::abort();
  for (auto _ : state) {
    auto image = caster.render(unchanged, s);
    benchmark::DoNotOptimize(image);
  }
  state.counters["pixels_cast"] = static_cast<double>(caster.last_stats().pixels_rendered);
}
BENCHMARK(BM_CompositeKeptPartials)->Unit(benchmark::kMillisecond)->MinTime(1)->UseRealTime();

// One playback cycle of an MVD file (1 % of full scale, noise-free vessels: high coherence):
// every step rendered with reuse (arg 1) or afresh (arg 0), time per step.
void BM_PlaybackMvd(benchmark::State& state) {
  static std::vector<uint8_t> bytes = [] {
    auto seq = phantom(8, 0);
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
