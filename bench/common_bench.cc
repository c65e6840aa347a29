// Google Benchmark suite for the shared core: the primitives every encoder and decoder leans on.
// Each family has a baseline in the same binary (memcpy for byte movers, one thread for the
// parallel phantom) so that results read as ratios, which survive a noisy shared machine.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <vector>

#include "v4d/byte_io.h"
#include "v4d/crc32.h"
#include "v4d/deflate.h"
#include "v4d/metrics.h"
#include "v4d/nifti_io.h"
#include "v4d/phantom.h"
#include "v4d/thread_pool.h"

namespace v4d {
namespace {

// Phantom voxels: realistic bytes (smooth anatomy, noise, empty background) for the byte movers.
std::vector<uint8_t> sample_bytes(size_t n) {
  PhantomOptions o;
  o.dims = {256, 256, 16};
  o.steps = 1;
  auto seq = make_phantom(o);
  Volume v;
  (void)(*seq)->read_step(0, v);
  std::vector<uint8_t> out(n);
  // From the middle of the volume: the first slices are empty background.
  const size_t start = v.byte_size() / 2;
  for (size_t i = 0; i < n; ++i) out[i] = v.bytes()[(start + i) % v.byte_size()];
  return out;
}

void BM_Memcpy(benchmark::State& state) {
  const auto src = sample_bytes(state.range(0));
  std::vector<uint8_t> dst(src.size());
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), src.size());
    benchmark::DoNotOptimize(dst.data());
  }
  state.SetBytesProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Memcpy)->Arg(4096)->Arg(1 << 20);

void BM_Crc32(benchmark::State& state) {
  const auto data = sample_bytes(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(crc32(data));
  state.SetBytesProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Crc32)->Arg(4096)->Arg(1 << 20);

void BM_DeflateCompress(benchmark::State& state) {
  const auto data = sample_bytes(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(deflate_compress(data, 6));
  state.SetBytesProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_DeflateCompress)->Arg(65536)->Arg(1 << 20);

void BM_InflateExact(benchmark::State& state) {
  const auto data = sample_bytes(state.range(0));
  const auto packed = *deflate_compress(data, 6);
  std::vector<uint8_t> out(data.size());
  for (auto _ : state) benchmark::DoNotOptimize(inflate_exact(packed, out));
  state.SetBytesProcessed(state.iterations() * state.range(0));
  state.counters["ratio"] = static_cast<double>(data.size()) / packed.size();
}
BENCHMARK(BM_InflateExact)->Arg(65536)->Arg(1 << 20);

void BM_ByteReaderU32(benchmark::State& state) {
  ByteWriter w;
  for (int i = 0; i < 1 << 16; ++i) w.u32(static_cast<uint32_t>(i * 2654435761u));
  const auto bytes = w.take();
  for (auto _ : state) {
    ByteReader r(bytes);
    uint32_t sum = 0;
    for (int i = 0; i < 1 << 16; ++i) sum += r.u32("v");
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(state.iterations() * bytes.size());
}
BENCHMARK(BM_ByteReaderU32);

void BM_ErrorAccumulatorU16(benchmark::State& state) {
  const auto a = sample_bytes(1 << 21), b = sample_bytes((1 << 21) + 2);
  std::span<const uint16_t> ra(reinterpret_cast<const uint16_t*>(a.data()), a.size() / 2);
  std::span<const uint16_t> rb(reinterpret_cast<const uint16_t*>(b.data() + 2), a.size() / 2);
  for (auto _ : state) {
    ErrorAccumulator acc;
    acc.add<uint16_t>(ra, rb);
    benchmark::DoNotOptimize(acc.stats());
  }
  state.SetItemsProcessed(state.iterations() * ra.size());
}
BENCHMARK(BM_ErrorAccumulatorU16);

// One phantom step at 256×256×64 u16 (8 MiB), on 1 thread and on 2: the ratio is the speed-up.
void BM_PhantomStep(benchmark::State& state) {
  ThreadPool pool(static_cast<unsigned>(state.range(1)));
  PhantomOptions o;
  o.kind = static_cast<PhantomKind>(state.range(0));
  o.dims = {256, 256, 64};
  o.steps = 4;
  o.pool = &pool;
  auto seq = make_phantom(o);
  Volume v;
  uint32_t t = 0;
  for (auto _ : state) {
    (void)(*seq)->read_step(t++ % o.steps, v);
    benchmark::DoNotOptimize(v.bytes().data());
  }
  state.SetBytesProcessed(state.iterations() * v.byte_size());
  state.SetLabel(std::string(phantom_kind_name(o.kind)) + ", " + std::to_string(state.range(1)) +
                 " thread(s)");
}
BENCHMARK(BM_PhantomStep)
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Streaming a 4D NIfTI back step by step: .nii (raw) against .nii.gz (gzip, what users have).
void BM_NiftiReadStep(benchmark::State& state) {
  const bool gz = state.range(0) != 0;
  const auto path = std::filesystem::temp_directory_path() /
                    ("v4d-bench-" + std::to_string(::getpid()) + (gz ? ".nii.gz" : ".nii"));
  PhantomOptions o;
  o.dims = {128, 128, 64};
  o.steps = 8;
  auto phantom = make_phantom(o);
  if (!write_nifti(**phantom, path).ok()) {
    state.SkipWithError("cannot write the NIfTI file");
    return;
  }
  Volume v;
  for (auto _ : state) {
    auto seq = open_nifti(path);
    for (uint32_t t = 0; t < (*seq)->step_count(); ++t) (void)(*seq)->read_step(t, v);
  }
  state.SetBytesProcessed(state.iterations() * v.byte_size() * o.steps);
  state.SetLabel(gz ? "nii.gz" : "nii");
  std::filesystem::remove(path);
}
BENCHMARK(BM_NiftiReadStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace v4d

BENCHMARK_MAIN();
