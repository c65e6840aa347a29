// Google Benchmark suite for the DLLO core (libdllo): building the linear level octree of one
// volume, and the closed loop over a sequence (key frame, then a dLLO per step), on the
// phantoms, lossless and at max-abs 1% of full scale. Baseline in the same binary: MVD encoding
// of the same sequence at the same bound (the conversion floor compares the two).
#include <benchmark/benchmark.h>

#include <unordered_map>

#include "dllo/llo.h"
#include "dllo/working_tree.h"
#include "mvd/encoder.h"
#include "v4d/block_coding.h"
#include "v4d/phantom.h"

namespace {

constexpr v4d::Dims kDims{192, 192, 64};
constexpr uint32_t kSteps = 8;

const v4d::InMemorySequence& cached(int kind) {
  static std::unique_ptr<v4d::InMemorySequence> seqs[3];
  auto& s = seqs[kind];
  if (!s) {
    v4d::PhantomOptions o;
    o.kind = static_cast<v4d::PhantomKind>(kind);
    o.dims = kDims;
    o.steps = kSteps;
    s = std::move(v4d::read_all(**v4d::make_phantom(o))).value();
  }
  return *s;
}

double bound_of(int64_t permille) { return permille / 1000.0 * 4095; }

void label(benchmark::State& state) {
  state.SetLabel(std::string(v4d::phantom_kind_name(static_cast<v4d::PhantomKind>(state.range(0)))) +
                 (state.range(1) ? " max-abs 1%" : " lossless"));
}

// What the file would hold, estimated outside the timed loop: per stored node a 6-byte key, then
// nothing (pseudo-empty), a value (8 bytes) or the leaf's voxels in the shared block codings
// (quantized within the bound). Voxel leaves are painted as their coding decodes them, so the
// closed loop stays exact.
uint64_t estimated_bytes(const v4d::InMemorySequence& seq, const dllo::Forest& forest, const dllo::BuildOptions& o) {
  dllo::WorkingTree tree(forest, seq.info().type, 0);
  v4d::Volume decoded;
  uint64_t bytes = 0;
  for (uint32_t t = 0; t < kSteps; ++t) {
    auto llo = *dllo::build_llo(seq.step(t), forest, o);
    std::unordered_map<uint64_t, uint64_t> coded;  // forest order → bytes of the leaf's record
    for (dllo::Leaf& l : llo) {
      uint64_t n = 6 + 8;
      if (l.kind == dllo::LeafKind::kVoxels) {
        auto enc = v4d::encode_block_auto(seq.info().type, forest.box(l.key).extent, l.voxels, o.max_error);
        n = 6 + 5 + enc->block.payload.size();
        l.voxels = enc->block.reconstruction;
      }
      coded[forest.order(l.key)] = n;
    }
    if (t == 0) {
      for (const auto& [order, n] : coded) bytes += n;
      (void)tree.reset(llo);
      (void)tree.reconstruct(decoded);
      continue;
    }
    const auto changes = dllo::diff_llo(llo, seq.step(t), o.max_error, tree, decoded);
    for (const dllo::Change& c : *changes) {
      bytes += c.pseudo_empty ? 6 : coded[forest.order(c.key)];
    }
  }
  return bytes;
}

// Args: phantom kind, bound in ‰ of full scale, minimum leaf level (leaves of 4³ or 8³ voxels).
void BM_DlloClosedLoop(benchmark::State& state) {
  const auto& seq = cached(static_cast<int>(state.range(0)));
  auto forest = *dllo::Forest::make(kDims, 5, static_cast<uint8_t>(state.range(2)));
  dllo::BuildOptions o;
  o.max_error = bound_of(state.range(1));
  size_t changes = 0, leaves = 0;
  for (auto _ : state) {
    dllo::WorkingTree tree(forest, seq.info().type, 0);
    v4d::Volume decoded;
    changes = leaves = 0;
    for (uint32_t t = 0; t < kSteps; ++t) {
      auto llo = *dllo::build_llo(seq.step(t), forest, o);
      leaves += llo.size();
      if (t == 0) {
        (void)tree.reset(llo);
        (void)tree.reconstruct(decoded);
        changes += llo.size();
      } else {
        changes += dllo::diff_llo(llo, seq.step(t), o.max_error, tree, decoded)->size();
      }
    }
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(seq.info().volume_bytes() * kSteps));
  state.counters["changed_share"] = static_cast<double>(changes) / static_cast<double>(leaves);
  state.counters["ratio"] = static_cast<double>(seq.info().volume_bytes() * kSteps) /
                            static_cast<double>(estimated_bytes(seq, forest, o));
  label(state);
}

void BM_MvdEncodeBaseline(benchmark::State& state) {
  auto& seq = const_cast<v4d::InMemorySequence&>(cached(static_cast<int>(state.range(0))));
  mvd::EncoderOptions o;
  if (state.range(1) > 0) {
    o.mode = mvd::ErrorMode::kMaxAbs;
    o.error_bound = bound_of(state.range(1));
  }
  for (auto _ : state) benchmark::DoNotOptimize(mvd::encode_to_memory(seq, o)->size());
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(seq.info().volume_bytes() * kSteps));
  label(state);
}

BENCHMARK(BM_DlloClosedLoop)->ArgsProduct({{0, 1, 2}, {0, 10}, {2, 3}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvdEncodeBaseline)->ArgsProduct({{0, 1, 2}, {0, 10}})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
