// Google Benchmark suite for MVD: encode (lossless, max-abs at 0.5% and 1% of full scale),
// full decode, and seek to a random step of a 100-step file, on the built-in phantoms. Baselines in the same binary:
// zlib deflate -6 of the same raw voxels (what .nii.gz costs) and its inflate.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "v4d/byte_source.h"
#include "v4d/deflate.h"
#include "v4d/phantom.h"

namespace {

constexpr v4d::Dims kDims{192, 192, 64};
constexpr uint32_t kSteps = 8;

std::unique_ptr<v4d::InMemorySequence> phantom(v4d::PhantomKind kind) {
  v4d::PhantomOptions o;
  o.kind = kind;
  o.dims = kDims;
  o.steps = kSteps;
  auto seq = v4d::make_phantom(o);
  return std::move(v4d::read_all(**seq)).value();
}

const v4d::InMemorySequence& cached(v4d::PhantomKind kind) {
  static std::unique_ptr<v4d::InMemorySequence> seqs[3];
  auto& s = seqs[static_cast<int>(kind)];
  if (!s) s = phantom(kind);
  return *s;
}

std::vector<uint8_t> raw_bytes(const v4d::InMemorySequence& seq) {
  std::vector<uint8_t> raw;
  for (uint32_t t = 0; t < seq.step_count(); ++t) {
    auto b = seq.step(t).bytes();
    raw.insert(raw.end(), b.begin(), b.end());
  }
  return raw;
}

mvd::EncoderOptions options(int64_t mode_permille) {
  mvd::EncoderOptions o;
  if (mode_permille > 0) {
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = mode_permille / 1000.0 * 4095;
  }
  return o;
}

void set_label(benchmark::State& state, int64_t kind, int64_t permille) {
  state.SetLabel(std::string(v4d::phantom_kind_name(static_cast<v4d::PhantomKind>(kind))) +
                 (permille ? " max-abs " + std::to_string(permille / 10.0) + "%" : " lossless"));
}

// Args: phantom kind, bound in ‰ of full scale (0 = lossless).
void BM_MvdEncode(benchmark::State& state) {
  auto& seq = const_cast<v4d::InMemorySequence&>(cached(static_cast<v4d::PhantomKind>(state.range(0))));
  const auto o = options(state.range(1));
  size_t size = 0;
  for (auto _ : state) size = mvd::encode_to_memory(seq, o)->size();
  const double raw = static_cast<double>(seq.info().volume_bytes() * kSteps);
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(raw));
  state.counters["ratio"] = raw / static_cast<double>(size);
  set_label(state, state.range(0), state.range(1));
}

void BM_MvdDecode(benchmark::State& state) {
  auto& seq = const_cast<v4d::InMemorySequence&>(cached(static_cast<v4d::PhantomKind>(state.range(0))));
  const auto file = *mvd::encode_to_memory(seq, options(state.range(1)));
  v4d::Volume v;
  for (auto _ : state) {
    auto reader = mvd::Reader::open(v4d::make_memory_source(file));
    while ((*reader)->next().ok()) (void)(*reader)->reconstruct(v);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(seq.info().volume_bytes() * kSteps));
  set_label(state, state.range(0), state.range(1));
}

// Seek floor: a random step of a 100-step file (13 GOVs of 8) costs at most one GOV's decode.
// BM_MvdSeek opens the file once and reads random steps; BM_MvdDecodeGov, its baseline, decodes
// the whole of one GOV (8 steps, each reconstructed) from the same file.
constexpr uint32_t kLongSteps = 100;

const std::vector<uint8_t>& long_file(int64_t permille) {
  static std::vector<uint8_t> files[2];
  auto& f = files[permille > 0];
  if (f.empty()) {
    v4d::PhantomOptions o;
    o.kind = v4d::PhantomKind::kHeart;
    o.dims = {128, 128, 48};
    o.steps = kLongSteps;
    auto seq = v4d::make_phantom(o);
    f = std::move(mvd::encode_to_memory(**seq, options(permille))).value();
  }
  return f;
}

void BM_MvdSeek(benchmark::State& state) {
  auto reader = std::move(mvd::Reader::open(v4d::make_memory_source(long_file(state.range(0))))).value();
  std::mt19937 rng(1);
  v4d::Volume v;
  for (auto _ : state) {
    (void)reader->seek(static_cast<uint32_t>(rng() % kLongSteps));
    (void)reader->next();
    (void)reader->reconstruct(v);
  }
  state.SetLabel(std::string("heart 128x128x48x100") + (state.range(0) ? " max-abs 1%" : " lossless"));
}

void BM_MvdDecodeGov(benchmark::State& state) {
  auto reader = std::move(mvd::Reader::open(v4d::make_memory_source(long_file(state.range(0))))).value();
  std::mt19937 rng(1);
  v4d::Volume v;
  for (auto _ : state) {
    const uint32_t gov = static_cast<uint32_t>(rng() % (kLongSteps / 8));
    (void)reader->seek(gov * 8);
    for (int t = 0; t < 8; ++t) {
      (void)reader->next();
      (void)reader->reconstruct(v);
    }
  }
  state.SetLabel(std::string("heart 128x128x48x100, one GOV") + (state.range(0) ? " max-abs 1%" : " lossless"));
}

// Baselines: zlib -6 over all raw voxels, as gzip'd NIfTI does, and its inflate.
void BM_Deflate6Raw(benchmark::State& state) {
  const auto raw = raw_bytes(cached(static_cast<v4d::PhantomKind>(state.range(0))));
  size_t size = 0;
  for (auto _ : state) size = v4d::deflate_compress(raw, 6)->size();
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(raw.size()));
  state.counters["ratio"] = static_cast<double>(raw.size()) / static_cast<double>(size);
  set_label(state, state.range(0), 0);
}

void BM_InflateRaw(benchmark::State& state) {
  const auto raw = raw_bytes(cached(static_cast<v4d::PhantomKind>(state.range(0))));
  const auto packed = *v4d::deflate_compress(raw, 6);
  std::vector<uint8_t> out(raw.size());
  for (auto _ : state) (void)v4d::inflate_exact(packed, out);
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(raw.size()));
  set_label(state, state.range(0), 0);
}

BENCHMARK(BM_Deflate6Raw)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvdEncode)->ArgsProduct({{0, 1, 2}, {0, 5, 10}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_InflateRaw)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvdDecode)->ArgsProduct({{0, 1, 2}, {0, 10}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvdDecodeGov)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvdSeek)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
