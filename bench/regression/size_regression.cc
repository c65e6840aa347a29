// v4d_size_regression: the encoded size of every (dataset, format, setting) of a fixed grid,
// against the checked-in bench/regression/sizes.csv (after zstd's tests/regression/results.csv).
// The encoders are deterministic, so any change of a size is a change of the encoders' output:
// a regression fails loudly, and an improvement is recorded on purpose, with `write`, in the same
// commit.
//
//   v4d_size_regression check CSV    exit 1 (and the differing rows) unless every size matches
//   v4d_size_regression write CSV    rewrite CSV from the current encoders
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "dllo/encoder.h"
#include "mvd/encoder.h"
#include "v4d/atomic_file.h"
#include "v4d/metrics.h"
#include "v4d/phantom.h"

namespace {

// Small enough for ctest (also under the sanitizers), large enough that blocks, octants and
// GOVs behave as on real data: 96×96×24, 8 steps, u16.
constexpr v4d::Dims kDims{96, 96, 24};
constexpr uint32_t kSteps = 8;

struct Row {
  std::string dataset, format, setting;
  uint64_t raw_bytes = 0, bytes = 0;
  std::string line() const {
    return dataset + "," + format + "," + setting + "," + std::to_string(raw_bytes) + "," + std::to_string(bytes);
  }
};

// A setting: its name and the encoders' options for it, given the dataset's value range.
struct Setting {
  std::string name;
  v4d::ErrorMode mode;
  std::function<double(double range)> bound;
};

std::vector<Setting> settings() {
  auto share = [](double s) { return [s](double range) { return std::floor(s * range); }; };
  auto fixed = [](double v) { return [v](double) { return v; }; };
  return {{"lossless", v4d::ErrorMode::kLossless, fixed(0)},
          {"max-abs 0.5%", v4d::ErrorMode::kMaxAbs, share(0.005)},
          {"max-abs 1%", v4d::ErrorMode::kMaxAbs, share(0.01)},
          {"max-abs 2%", v4d::ErrorMode::kMaxAbs, share(0.02)},
          {"ned 0.1", v4d::ErrorMode::kNed, fixed(0.1)}};
}

v4d::Result<std::vector<Row>> measure() {
  std::vector<Row> rows;
  for (auto kind : {v4d::PhantomKind::kVessels, v4d::PhantomKind::kHeart, v4d::PhantomKind::kAbdomen}) {
    v4d::PhantomOptions p;
    p.kind = kind;
    p.dims = kDims;
    p.steps = kSteps;
    V4D_ASSIGN_OR_RETURN(auto phantom, v4d::make_phantom(p));
    V4D_ASSIGN_OR_RETURN(auto seq, v4d::read_all(*phantom));
    v4d::ErrorAccumulator acc;
    for (uint32_t t = 0; t < kSteps; ++t) V4D_RETURN_IF_ERROR(acc.add(seq->step(t), seq->step(t)));
    const double range = acc.stats().ref_max - acc.stats().ref_min;
    const uint64_t raw = seq->info().volume_bytes() * kSteps;
    for (const Setting& s : settings()) {
      mvd::EncoderOptions m;
      m.mode = s.mode;
      m.error_bound = s.bound(range);
      V4D_ASSIGN_OR_RETURN(auto mvd_file, mvd::encode_to_memory(*seq, m));
      rows.push_back({v4d::phantom_kind_name(kind), "mvd", s.name, raw, mvd_file.size()});
      dllo::EncoderOptions d;
      d.mode = s.mode;
      d.error_bound = s.bound(range);
      V4D_ASSIGN_OR_RETURN(auto dllo_file, dllo::encode_to_memory(*seq, d));
      rows.push_back({v4d::phantom_kind_name(kind), "dllo", s.name, raw, dllo_file.size()});
    }
  }
  return rows;
}

constexpr const char* kHeader = "dataset,format,setting,raw_bytes,bytes";

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 || (std::string(argv[1]) != "check" && std::string(argv[1]) != "write")) {
    std::fprintf(stderr, "usage: v4d_size_regression check|write CSV\n");
    return 2;
  }
  auto rows = measure();
  if (!rows.ok()) {
    std::fprintf(stderr, "v4d_size_regression: %s\n", rows.status().to_string().c_str());
    return 1;
  }
  std::string csv = std::string(kHeader) + "\n";
  for (const Row& r : *rows) csv += r.line() + "\n";
  if (std::string(argv[1]) == "write") {
    if (auto s = v4d::write_file_atomically(argv[2], {reinterpret_cast<const uint8_t*>(csv.data()), csv.size()});
        !s.ok()) {
      std::fprintf(stderr, "v4d_size_regression: %s\n", s.to_string().c_str());
      return 1;
    }
    std::printf("wrote %zu rows to %s\n", rows->size(), argv[2]);
    return 0;
  }
  std::ifstream in(argv[2]);
  std::stringstream expected;
  expected << in.rdbuf();
  if (expected.str() == csv) {
    std::printf("%zu encoded sizes as recorded in %s\n", rows->size(), argv[2]);
    return 0;
  }
  std::fprintf(stderr, "encoded sizes differ from %s (expected, then now):\n", argv[2]);
  std::istringstream a(expected.str()), b(csv);
  for (std::string la, lb; std::getline(a, la), std::getline(b, lb), !la.empty() || !lb.empty(); la.clear(), lb.clear()) {
    if (la != lb) std::fprintf(stderr, "  - %s\n  + %s\n", la.c_str(), lb.c_str());
  }
  std::fprintf(stderr, "an intended change records the new sizes: v4d_size_regression write %s\n", argv[2]);
  return 1;
}
