// v4d encode | decode | verify: the commands of the two formats (MVD, DLLO).
#include <unistd.h>

#include <bit>
#include <chrono>
#include <optional>
#include <cstdio>
#include <string>

#include "args.h"
#include "commands.h"
#include "dllo/encoder.h"
#include "dllo/reader.h"
#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "v4d/atomic_file.h"
#include "v4d/read_ahead.h"
#include "sequence_input.h"
#include "v4d/metrics.h"
#include "v4d/nifti_io.h"
#include "v4d/sequence_io.h"
#include "progress_bar.h"

namespace v4d::cli {
namespace {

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

// The options both encoders share: the error mode, GOV length, threads.
struct CommonEncodeOptions {
  ErrorMode mode = ErrorMode::kLossless;
  double bound = 0;
  std::optional<uint32_t> gov_length;
  std::unique_ptr<ThreadPool> pool;
};

// Parses them; an empty string on success, else the usage message.
std::string parse_common(const Args& args, CommonEncodeOptions& o) {
  const int modes = args.has("--lossless") + args.has("--max-error") + args.has("--ned");
  if (modes > 1) return "choose one of --lossless, --max-error, --ned";
  if (auto e = args.value("--max-error")) {
    auto v = parse_double(*e, "--max-error");
    if (!v.ok() || *v < 0) return "--max-error takes a number ≥ 0 (stored units)";
    o.mode = ErrorMode::kMaxAbs;
    o.bound = *v;
  }
  if (auto d = args.value("--ned")) {
    auto v = parse_double(*d, "--ned");
    if (!v.ok() || *v < 0) return "--ned takes a number ≥ 0";
    o.mode = ErrorMode::kNed;
    o.bound = *v;
  }
  if (auto g = args.value("--gov")) {
    auto v = parse_uint(*g, "--gov");
    if (!v.ok() || *v < 1 || *v > UINT32_MAX) return "--gov takes a step count ≥ 1";
    o.gov_length = static_cast<uint32_t>(*v);
  }
  if (auto n = args.value("--threads")) {
    auto v = parse_uint(*n, "--threads");
    if (!v.ok() || *v < 1 || *v > 256) return "--threads takes 1..256";
    o.pool = std::make_unique<ThreadPool>(static_cast<unsigned>(*v));
  }
  return {};
}

// Options only one format has: an error naming the format they belong to.
std::string reject_flags(const Args& args, std::initializer_list<const char*> flags, const char* format) {
  for (const char* f : flags) {
    if (args.has(f)) return std::string(f) + " is for " + format + " output";
  }
  return {};
}

void print_summary(const std::string& out, ErrorMode mode, uint32_t steps, uint32_t govs, uint64_t in_bytes,
                   uint64_t out_bytes, const std::string& errors, double seconds) {
  std::printf("wrote %s: %s, %u steps in %u GOVs, ratio %.2f:1 (%llu -> %llu bytes), %s, %.1f MB/s\n", out.c_str(),
              error_mode_name(mode), steps, govs, static_cast<double>(in_bytes) / static_cast<double>(out_bytes),
              static_cast<unsigned long long>(in_bytes), static_cast<unsigned long long>(out_bytes), errors.c_str(),
              static_cast<double>(in_bytes) / 1e6 / seconds);
}

// Copies the shared options into a format's encoder options (both name them alike).
template <class Options>
void apply_common(const Args& args, const CommonEncodeOptions& common, ProgressBar& bar, Options& options) {
  options.mode = common.mode;
  options.error_bound = common.bound;
  if (common.gov_length) options.gov_length = *common.gov_length;
  options.pool = common.pool.get();
  if (!args.has("--quiet")) options.progress = [&bar](uint32_t done, uint32_t total) { bar.update(done, total); };
}

int encode_mvd(const Args& args, VolumeSequence& input, const std::string& out, const CommonEncodeOptions& common,
               ProgressBar& bar) {
  constexpr const char* kName = "encode";
  if (auto bad = reject_flags(args, {"--min-leaf", "--variance", "--background"}, "DLLO"); !bad.empty()) {
    return usage_error(kName, bad);
  }
  mvd::EncoderOptions options;
  apply_common(args, common, bar, options);
  if (auto b = args.value("--block")) {
    auto list = parse_uint_list(*b, "--block");
    if (!list.ok() || list->size() != 3) return usage_error(kName, "--block takes X,Y,Z");
    options.block = Dims{(*list)[0], (*list)[1], (*list)[2]};
  }
  if (auto q = args.value("--quantizer-share")) {
    auto v = parse_double(*q, "--quantizer-share");
    if (!v.ok() || *v < 0 || *v > 1) return usage_error(kName, "--quantizer-share takes 0..1");
    options.quantizer_share = *v;
  }
  if (auto p = args.value("--payload")) {
    if (*p == "deflate") options.payload_entropy = {EntropyCoder::kDeflate, 6};
    else if (*p != "zstd") return usage_error(kName, "--payload takes zstd or deflate");
  }
  const auto start = std::chrono::steady_clock::now();
  mvd::EncodeStats stats;
  if (Status s = mvd::encode(input, out, options, &stats); !s.ok()) return fail(kName, s);
  char errors[96];
  std::snprintf(errors, sizeof errors, "max abs error %.6g, max NED %.6g", stats.max_abs_error, stats.max_ned);
  print_summary(out, options.mode, input.step_count(), stats.govs, stats.input_bytes, stats.output_bytes, errors,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return kExitOk;
}

int encode_dllo(const Args& args, VolumeSequence& input, const std::string& out, const CommonEncodeOptions& common,
                ProgressBar& bar) {
  constexpr const char* kName = "encode";
  if (auto bad = reject_flags(args, {"--block", "--quantizer-share", "--payload"}, "MVD"); !bad.empty()) {
    return usage_error(kName, bad);
  }
  dllo::EncoderOptions options;
  apply_common(args, common, bar, options);
  if (auto m = args.value("--min-leaf")) {
    auto v = parse_uint(*m, "--min-leaf");
    if (!v.ok() || *v < 1 || *v > 1024 || (*v & (*v - 1)) != 0) {
      return usage_error(kName, "--min-leaf takes a power of two 1..1024 (leaf edge in voxels)");
    }
    options.min_leaf_level = static_cast<uint8_t>(std::countr_zero(*v));
  }
  if (auto n = args.value("--variance")) {
    auto v = parse_double(*n, "--variance");
    if (!v.ok() || *v < 0) return usage_error(kName, "--variance takes a number ≥ 0");
    options.variance_threshold = *v;
  }
  if (auto b = args.value("--background")) {
    auto v = parse_double(*b, "--background");
    if (!v.ok()) return usage_error(kName, "--background takes a voxel value");
    options.background = *v;
  }
  const auto start = std::chrono::steady_clock::now();
  dllo::EncodeStats stats;
  if (Status s = dllo::encode(input, out, options, &stats); !s.ok()) return fail(kName, s);
  char errors[192];
  std::snprintf(errors, sizeof errors,
                "max abs error %.6g, max octant NED %.6g, %llu key-frame and %llu delta octants, %llu dense steps",
                stats.max_abs_error, stats.max_ned, static_cast<unsigned long long>(stats.key_frame_octants),
                static_cast<unsigned long long>(stats.delta_octants),
                static_cast<unsigned long long>(stats.dense_steps));
  print_summary(out, options.mode, input.step_count(), stats.govs, stats.input_bytes, stats.output_bytes, errors,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return kExitOk;
}

}  // namespace

int run_encode(int argc, char** argv) {
  constexpr const char* kName = "encode";
  auto args = Args::parse(argc, argv,
                          {"--max-error", "--ned", "--block", "--gov", "--threads", "--size", "--quantizer-share",
                           "--payload", "--min-leaf", "--variance", "--background"},
                          {"--lossless", "--quiet", "--sync"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  if (args->positional().size() != 2) return usage_error(kName, "expected IN and OUT (.mvd or .dllo)");
  const std::string& in = args->positional()[0];
  const std::string& out = args->positional()[1];
  if (!is_mvd_path(out) && !is_dllo_path(out)) return usage_error(kName, "the output must end in .mvd or .dllo");
  CommonEncodeOptions common;
  if (auto bad = parse_common(*args, common); !bad.empty()) return usage_error(kName, bad);
  auto input = open_input(in, args->value("--size"));
  if (!input.ok()) return fail(kName, input.status());
  ProgressBar bar("encoding");
  return is_mvd_path(out) ? encode_mvd(*args, **input, out, common, bar) : encode_dllo(*args, **input, out, common, bar);
}

int run_decode(int argc, char** argv) {
  constexpr const char* kName = "decode";
  auto args = Args::parse(argc, argv, {"--time", "--range", "--raw"}, {"--sync", "--strict"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  const auto raw = args->value("--raw");
  if (raw && (args->positional().size() != 1 || !args->has("--time"))) {
    return usage_error(kName, "--raw OUT takes IN and --time T, no other OUT");
  }
  if (!raw && args->positional().size() != 2) return usage_error(kName, "expected IN (.mvd or .dllo) and OUT");
  if (args->has("--time") && args->has("--range")) return usage_error(kName, "choose --time or --range");
  const std::string out = raw ? *raw : args->positional()[1];
  if (!raw) {
    if (auto f = sequence_file_format(out); !f.ok()) return usage_error(kName, f.status().message());
  }
  const std::string& in = args->positional()[0];
  if (!is_mvd_path(in) && !is_dllo_path(in)) return usage_error(kName, "the input must end in .mvd or .dllo");
  auto input = open_coded(in, 0, args->has("--strict"));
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
  if (raw) {  // the conformance protocol: one step's voxels, nothing else
    Volume volume;
    if (Status s = (*input)->read_step(first, volume); !s.ok()) return fail(kName, s);
    if (Status s = write_file_atomically(out, volume.bytes()); !s.ok()) return fail(kName, s);
    return kExitOk;
  }
  StepRange range(**input, first, count);
  ReadAheadSequence ahead(range);  // decode step t + 1 while step t is written
  if (Status s = write_sequence(ahead, out); !s.ok()) return fail(kName, s);
  std::printf("wrote %s: steps %u..%u\n", out.c_str(), first, first + count - 1);
  return kExitOk;
}

namespace {

template <class Report>
int print_report(const Report& report) {
  const auto& info = report.info;
  if (info.index_rebuilt) std::printf("footer or GOV index missing or damaged: GOVs found by scanning\n");
  for (const auto& g : report.govs) {
    std::printf("GOV steps %u..%u at byte %llu: %s\n", g.gov.first_step, g.gov.first_step + g.gov.step_count - 1,
                static_cast<unsigned long long>(g.gov.offset), g.status.ok() ? "ok" : g.status.to_string().c_str());
  }
  std::printf("%u of %u steps intact: %s\n", report.intact_steps, info.step_count, report.ok() ? "ok" : "DAMAGED");
  return report.ok() ? kExitOk : kExitFailure;
}

}  // namespace

int run_verify(int argc, char** argv) {
  constexpr const char* kName = "verify";
  auto args = Args::parse(argc, argv, {}, {"--strict"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (args->positional().size() != 1) return usage_error(kName, "expected one FILE (.mvd or .dllo)");
  const std::string& path = args->positional()[0];
  if (is_dllo_path(path)) {
    dllo::ReaderOptions options;
    options.strict = args->has("--strict");
    auto report = dllo::verify(path, options);
    if (!report.ok()) return fail(kName, report.status());
    return print_report(*report);
  }
  if (!is_mvd_path(path)) return usage_error(kName, "the file must end in .mvd or .dllo");
  mvd::ReaderOptions options;
  options.strict = args->has("--strict");
  auto report = mvd::verify(path, options);
  if (!report.ok()) return fail(kName, report.status());
  return print_report(*report);
}

}  // namespace v4d::cli
