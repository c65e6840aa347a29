// v4d encode | decode | verify: the MVD commands.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "args.h"
#include "commands.h"
#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "v4d/read_ahead.h"
#include "sequence_input.h"
#include "v4d/metrics.h"
#include "v4d/nifti_io.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {
namespace {

// A one-line progress bar on stderr, drawn only on a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(const char* label) : label_(label), enabled_(::isatty(2) != 0) {}
  void update(uint32_t done, uint32_t total) {
    if (!enabled_ || total == 0) return;
    const int width = 30, filled = static_cast<int>(int64_t{width} * done / total);
    std::fprintf(stderr, "\r%s [%s%s] %u/%u", label_, std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total);
    if (done == total) std::fprintf(stderr, "\r%*s\r", width + 40, "");
  }

 private:
  const char* label_;
  bool enabled_;
};

// A sequence view over steps [first, first + count) of another.
class StepRange final : public VolumeSequence {
 public:
  StepRange(VolumeSequence& inner, uint32_t first, uint32_t count) : inner_(inner), first_(first), count_(count) {}
  const VolumeInfo& info() const override { return inner_.info(); }
  uint32_t step_count() const override { return count_; }
  Status read_step(uint32_t t, Volume& out) override { return inner_.read_step(first_ + t, out); }

 private:
  VolumeSequence& inner_;
  uint32_t first_, count_;
};

}  // namespace

int run_encode(int argc, char** argv) {
  constexpr const char* kName = "encode";
  auto args = Args::parse(argc, argv, {"--max-error", "--ned", "--block", "--gov", "--threads", "--size",
                                       "--quantizer-share", "--payload"},
                          {"--lossless", "--quiet", "--sync"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  if (args->positional().size() != 2) return usage_error(kName, "expected IN and OUT.mvd");
  const std::string& in = args->positional()[0];
  const std::string& out = args->positional()[1];
  if (!is_mvd_path(out)) return usage_error(kName, "the output must end in .mvd");

  mvd::EncoderOptions options;
  const int modes = args->has("--lossless") + args->has("--max-error") + args->has("--ned");
  if (modes > 1) return usage_error(kName, "choose one of --lossless, --max-error, --ned");
  if (auto e = args->value("--max-error")) {
    auto v = parse_double(*e, "--max-error");
    if (!v.ok() || *v < 0) return usage_error(kName, "--max-error takes a number ≥ 0 (stored units)");
    options.mode = mvd::ErrorMode::kMaxAbs;
    options.error_bound = *v;
  }
  if (auto d = args->value("--ned")) {
    auto v = parse_double(*d, "--ned");
    if (!v.ok() || *v < 0) return usage_error(kName, "--ned takes a number ≥ 0");
    options.mode = mvd::ErrorMode::kNed;
    options.error_bound = *v;
  }
  if (auto b = args->value("--block")) {
    auto list = parse_uint_list(*b, "--block");
    if (!list.ok() || list->size() != 3) return usage_error(kName, "--block takes X,Y,Z");
    options.block = Dims{(*list)[0], (*list)[1], (*list)[2]};
  }
  if (auto g = args->value("--gov")) {
    auto v = parse_uint(*g, "--gov");
    if (!v.ok() || *v < 1 || *v > UINT32_MAX) return usage_error(kName, "--gov takes a step count ≥ 1");
    options.gov_length = static_cast<uint32_t>(*v);
  }
  if (auto q = args->value("--quantizer-share")) {
    auto v = parse_double(*q, "--quantizer-share");
    if (!v.ok() || *v < 0 || *v > 1) return usage_error(kName, "--quantizer-share takes 0..1");
    options.quantizer_share = *v;
  }
  if (auto p = args->value("--payload")) {
    if (*p == "deflate") options.payload_entropy = {EntropyCoder::kDeflate, 6};
    else if (*p != "zstd") return usage_error(kName, "--payload takes zstd or deflate");
  }
  std::unique_ptr<ThreadPool> pool;
  if (auto n = args->value("--threads")) {
    auto v = parse_uint(*n, "--threads");
    if (!v.ok() || *v < 1 || *v > 256) return usage_error(kName, "--threads takes 1..256");
    pool = std::make_unique<ThreadPool>(static_cast<unsigned>(*v));
    options.pool = pool.get();
  }
  auto input = open_input(in, args->value("--size"));
  if (!input.ok()) return fail(kName, input.status());
  ProgressBar bar("encoding");
  if (!args->has("--quiet")) options.progress = [&](uint32_t done, uint32_t total) { bar.update(done, total); };

  const auto start = std::chrono::steady_clock::now();
  mvd::EncodeStats stats;
  if (Status s = mvd::encode(**input, out, options, &stats); !s.ok()) return fail(kName, s);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %s: %s, %u steps in %u GOVs, ratio %.2f:1 (%llu -> %llu bytes), max abs error %.6g, "
              "max NED %.6g, %.1f MB/s\n",
              out.c_str(), mvd::error_mode_name(options.mode), (*input)->step_count(), stats.govs,
              static_cast<double>(stats.input_bytes) / static_cast<double>(stats.output_bytes),
              static_cast<unsigned long long>(stats.input_bytes),
              static_cast<unsigned long long>(stats.output_bytes), stats.max_abs_error, stats.max_ned,
              static_cast<double>(stats.input_bytes) / 1e6 / seconds);
  return kExitOk;
}

int run_decode(int argc, char** argv) {
  constexpr const char* kName = "decode";
  auto args = Args::parse(argc, argv, {"--time", "--range"}, {"--sync"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  if (args->positional().size() != 2) return usage_error(kName, "expected IN.mvd and OUT");
  if (args->has("--time") && args->has("--range")) return usage_error(kName, "choose --time or --range");
  const std::string& out = args->positional()[1];
  if (auto f = sequence_file_format(out); !f.ok()) return usage_error(kName, f.status().message());
  auto input = mvd::open_sequence(args->positional()[0]);
  if (!input.ok()) return fail(kName, input.status());
  uint32_t first = 0, count = (*input)->step_count();
  if (auto t = args->value("--time")) {
    auto v = parse_uint(*t, "--time");
    if (!v.ok()) return usage_error(kName, v.status().message());
    if (*v >= count) return fail(kName, Status(ErrorCode::kNotFound, "the file has steps 0.." + std::to_string(count - 1)));
    first = static_cast<uint32_t>(*v);
    count = 1;
  }
  if (auto r = args->value("--range")) {
    const size_t colon = r->find(':');
    if (colon == std::string::npos) return usage_error(kName, "--range takes a:b (steps a..b-1)");
    auto a = parse_uint(r->substr(0, colon), "--range");
    auto b = parse_uint(r->substr(colon + 1), "--range");
    if (!a.ok() || !b.ok() || *a >= *b) return usage_error(kName, "--range takes a:b with a < b");
    if (*b > count) return fail(kName, Status(ErrorCode::kNotFound, "the file has steps 0.." + std::to_string(count - 1)));
    first = static_cast<uint32_t>(*a);
    count = static_cast<uint32_t>(*b - *a);
  }
  StepRange range(**input, first, count);
  ReadAheadSequence ahead(range);  // decode step t + 1 while step t is written
  if (Status s = write_sequence(ahead, out); !s.ok()) return fail(kName, s);
  std::printf("wrote %s: steps %u..%u\n", out.c_str(), first, first + count - 1);
  return kExitOk;
}

int run_verify(int argc, char** argv) {
  constexpr const char* kName = "verify";
  auto args = Args::parse(argc, argv, {}, {"--strict"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (args->positional().size() != 1) return usage_error(kName, "expected one FILE.mvd");
  mvd::ReaderOptions options;
  options.strict = args->has("--strict");
  auto report = mvd::verify(args->positional()[0], options);
  if (!report.ok()) return fail(kName, report.status());
  const auto& info = report->info;
  if (info.index_rebuilt) std::printf("footer or GOV index missing or damaged: GOVs found by scanning\n");
  for (const mvd::GovCheck& g : report->govs) {
    std::printf("GOV steps %u..%u at byte %llu: %s\n", g.gov.first_step, g.gov.first_step + g.gov.step_count - 1,
                static_cast<unsigned long long>(g.gov.offset), g.status.ok() ? "ok" : g.status.to_string().c_str());
  }
  std::printf("%u of %u steps intact: %s\n", report->intact_steps, info.step_count, report->ok() ? "ok" : "DAMAGED");
  return report->ok() ? kExitOk : kExitFailure;
}

}  // namespace v4d::cli
