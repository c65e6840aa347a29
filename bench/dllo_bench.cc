// Google Benchmark suite for DLLO files (libdllo): encoding a sequence (key frame, then a
// closed-loop dLLO per step) and decoding it, on the phantoms and a noise-free heart (the
// high-coherence case), lossless and at max-abs 1% of full scale. Baselines in the same binary:
// MVD encoding of the same sequence at the same bound, and zlib -6 of the raw voxels (what a
// .nii.gz holds) as a counter.
#include <benchmark/benchmark.h>

#include <map>

#include "dllo/encoder.h"
#include "dllo/reader.h"
#include "mvd/encoder.h"
#include "v4d/byte_source.h"
#include "v4d/deflate.h"
#include "v4d/phantom.h"

namespace {

constexpr v4d::Dims kDims{192, 192, 64};
constexpr uint32_t kSteps = 8;
constexpr int kNoiseFreeHeart = 3;  // dataset index after the three phantoms

const v4d::InMemorySequence& cached(int dataset) {
  static std::unique_ptr<v4d::InMemorySequence> seqs[4];
  auto& s = seqs[dataset];
  if (!s) {
    v4d::PhantomOptions o;
    o.kind = dataset == kNoiseFreeHeart ? v4d::PhantomKind::kHeart : static_cast<v4d::PhantomKind>(dataset);
    if (dataset == kNoiseFreeHeart) o.noise = 0;
    o.dims = kDims;
    o.steps = kSteps;
    s = std::move(v4d::read_all(**v4d::make_phantom(o))).value();
  }
  return *s;
}

double bound_of(int64_t permille) { return permille / 1000.0 * 4095; }
uint64_t raw_bytes() { return kDims.voxel_count() * 2 * kSteps; }

void label(benchmark::State& state) {
  const int d = static_cast<int>(state.range(0));
  state.SetLabel(std::string(d == kNoiseFreeHeart ? "heart, no noise"
                                                  : v4d::phantom_kind_name(static_cast<v4d::PhantomKind>(d))) +
                 (state.range(1) ? " max-abs 1%" : " lossless"));
}

dllo::EncoderOptions dllo_options(int64_t permille) {
  dllo::EncoderOptions o;
  if (permille > 0) {
    o.mode = dllo::ErrorMode::kMaxAbs;
    o.error_bound = bound_of(permille);
  }
  return o;
}

const std::vector<uint8_t>& cached_file(int dataset, int64_t permille) {
  static std::map<std::pair<int, int64_t>, std::vector<uint8_t>> files;
  auto& f = files[{dataset, permille}];
  if (f.empty()) f = *dllo::encode_to_memory(const_cast<v4d::InMemorySequence&>(cached(dataset)), dllo_options(permille));
  return f;
}

double gzip_ratio(int dataset) {
  static std::map<int, double> ratios;
  if (!ratios.count(dataset)) {
    std::vector<uint8_t> all;
    for (uint32_t t = 0; t < kSteps; ++t) {
      auto b = cached(dataset).step(t).bytes();
      all.insert(all.end(), b.begin(), b.end());
    }
    ratios[dataset] = static_cast<double>(all.size()) / static_cast<double>(v4d::deflate_compress(all, 6)->size());
  }
  return ratios[dataset];
}

// Args: dataset, bound in ‰ of full scale.
void BM_DlloEncode(benchmark::State& state) {
  auto& seq = const_cast<v4d::InMemorySequence&>(cached(static_cast<int>(state.range(0))));
  size_t bytes = 0;
  for (auto _ : state) bytes = dllo::encode_to_memory(seq, dllo_options(state.range(1)))->size();
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(raw_bytes()));
  state.counters["ratio"] = static_cast<double>(raw_bytes()) / static_cast<double>(bytes);
  state.counters["gzip6_ratio"] = gzip_ratio(static_cast<int>(state.range(0)));
  label(state);
}

void BM_MvdEncodeBaseline(benchmark::State& state) {
  auto& seq = const_cast<v4d::InMemorySequence&>(cached(static_cast<int>(state.range(0))));
  mvd::EncoderOptions o;
  if (state.range(1) > 0) {
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = bound_of(state.range(1));
  }
  size_t bytes = 0;
  for (auto _ : state) bytes = mvd::encode_to_memory(seq, o)->size();
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(raw_bytes()));
  state.counters["ratio"] = static_cast<double>(raw_bytes()) / static_cast<double>(bytes);
  label(state);
}

// Args: dataset, bound ‰, which steps: 0 the key frame (step 0), 1 the dLLOs (steps 1..7, time
// per step). Applying a dLLO should cost what changed, not the volume.
void BM_DlloDecodeStep(benchmark::State& state) {
  const auto& file = cached_file(static_cast<int>(state.range(0)), state.range(1));
  auto reader = std::move(dllo::Reader::open(v4d::make_memory_source(file))).value();
  const bool deltas = state.range(2) == 1;
  for (auto _ : state) {
    state.PauseTiming();
    (void)reader->seek(0);
    if (deltas) (void)reader->next();
    state.ResumeTiming();
    for (uint32_t t = deltas ? 1 : 0; t < (deltas ? kSteps : 1); ++t) benchmark::DoNotOptimize(reader->next());
  }
  const int64_t steps = deltas ? kSteps - 1 : 1;
  state.SetItemsProcessed(state.iterations() * steps);
  state.SetBytesProcessed(state.iterations() * steps * static_cast<int64_t>(kDims.voxel_count() * 2));
  label(state);
}

BENCHMARK(BM_DlloEncode)->ArgsProduct({{0, 1, 2, 3}, {0, 10}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvdEncodeBaseline)->ArgsProduct({{0, 1, 2, 3}, {0, 10}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DlloDecodeStep)->ArgsProduct({{0, 1, 2, 3}, {0, 10}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
