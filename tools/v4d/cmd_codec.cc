// v4d encode | decode | verify: the commands of the two formats (MVD, DLLO).
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <type_traits>
#include <chrono>
#include <optional>
#include <cstdio>
#include <string>

#include "args.h"
#include "command_io.h"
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
  std::optional<double> physical_bound;  // --max-error-physical: the bound before scaling
  std::optional<uint32_t> gov_length;
  std::unique_ptr<ThreadPool> pool;
};

// Parses them; an empty string on success, else the usage message.
std::string parse_common(const Args& args, CommonEncodeOptions& o) {
  const int modes = args.has("--lossless") + args.has("--max-error") + args.has("--ned") +
                    args.has("--max-error-physical");
  if (modes > 1) return "choose one of --lossless, --max-error, --max-error-physical, --ned";
  if (auto e = args.value("--max-error-physical")) {
    auto v = parse_double(*e, "--max-error-physical");
    if (!v.ok() || *v < 0) return "--max-error-physical takes a number ≥ 0 (physical units)";
    o.mode = ErrorMode::kMaxAbs;
    o.physical_bound = *v;
  }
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

// A bound in physical units (value = scl_slope · stored + scl_inter) as a bound on stored values:
// E / |slope|, rounded down for integer voxels so that the physical bound still holds; E itself
// where the file has no scaling (slope 0 or 1).
double stored_bound(double physical, const VolumeInfo& info) {
  const double slope = info.scale_slope == 0 ? 1.0 : std::fabs(info.scale_slope);
  const double stored = physical / slope;
  // Floating voxels: one step toward zero, so that |slope| times the bound cannot round above E.
  return is_integer_voxel_type(info.type) ? std::floor(stored) : std::nextafter(stored, 0.0);
}

// Options only one format has: an error naming the format they belong to.
std::string reject_flags(const Args& args, std::initializer_list<const char*> flags, const char* format) {
  for (const char* f : flags) {
    if (args.has(f)) return std::string(f) + " is for " + format + " output";
  }
  return {};
}

void print_summary(const Console& console, const std::string& out, ErrorMode mode, uint32_t steps, uint32_t govs,
                   uint64_t in_bytes, uint64_t out_bytes, const std::string& errors, double seconds) {
  console.info("wrote %s: %s, %u steps in %u GOVs, ratio %.2f:1 (%llu -> %llu bytes), %s, %.1f MB/s\n",
               output_name(out),
              error_mode_name(mode), steps, govs, static_cast<double>(in_bytes) / static_cast<double>(out_bytes),
              static_cast<unsigned long long>(in_bytes), static_cast<unsigned long long>(out_bytes), errors.c_str(),
              static_cast<double>(in_bytes) / 1e6 / seconds);
}

// Copies the shared options into a format's encoder options (both name them alike).
template <class Options>
void apply_common(const CommonEncodeOptions& common, ProgressBar& bar, Options& options) {
  options.mode = common.mode;
  options.error_bound = common.bound;
  if (common.gov_length) options.gov_length = *common.gov_length;
  options.pool = common.pool.get();
  options.progress = [&bar](uint32_t done, uint32_t total) { bar.update(done, total); };
}

int encode_mvd(const Args& args, VolumeSequence& input, const std::string& out, const CommonEncodeOptions& common,
               const Console& console, ProgressBar& bar) {
  constexpr const char* kName = "encode";
  if (auto bad = reject_flags(args, {"--min-leaf", "--variance", "--background"}, "DLLO"); !bad.empty()) {
    return usage_error(kName, bad);
  }
  mvd::EncoderOptions options;
  apply_common(common, bar, options);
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
  print_summary(console, out, options.mode, input.step_count(), stats.govs, stats.input_bytes, stats.output_bytes, errors,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return kExitOk;
}

int encode_dllo(const Args& args, VolumeSequence& input, const std::string& out, const CommonEncodeOptions& common,
                const Console& console, ProgressBar& bar) {
  constexpr const char* kName = "encode";
  if (auto bad = reject_flags(args, {"--block", "--quantizer-share", "--payload"}, "MVD"); !bad.empty()) {
    return usage_error(kName, bad);
  }
  dllo::EncoderOptions options;
  apply_common(common, bar, options);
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
  print_summary(console, out, options.mode, input.step_count(), stats.govs, stats.input_bytes, stats.output_bytes, errors,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return kExitOk;
}

}  // namespace

namespace {

// encode's output format: by OUT's extension, or --format for standard output.
Result<bool> output_is_mvd(const Args& args, const std::string& out) {
  const auto format = args.value("--format");
  V4D_RETURN_ERROR_IF(format && *format != "mvd" && *format != "dllo", ErrorCode::kInvalidArgument,
                      "--format takes mvd or dllo");
  if (is_stdio(out)) return !format || *format == "mvd";
  V4D_RETURN_ERROR_IF(!is_mvd_path(out) && !is_dllo_path(out), ErrorCode::kInvalidArgument,
                      "the output must end in .mvd or .dllo (or be - with --format)");
  V4D_RETURN_ERROR_IF(format && (*format == "mvd") != is_mvd_path(out), ErrorCode::kInvalidArgument,
                      "--format " + *format + " disagrees with '" + out + "'");
  return is_mvd_path(out);
}

}  // namespace

int run_encode(int argc, char** argv) {
  constexpr const char* kName = "encode";
  auto args = Args::parse(argc, argv,
                          {"--max-error", "--ned", "--block", "--gov", "--threads", "--size", "--quantizer-share",
                           "--payload", "--min-leaf", "--variance", "--background", "--output", "--format",
                           "--max-error-physical"},
                          {"--lossless", "--quiet", "--verbose", "--sync", "--force", "--allow-nonfinite"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  auto files = split_inputs_and_output(*args, 1, "IN and OUT (.mvd or .dllo)");
  if (!files.ok()) return usage_error(kName, files.status().message());
  const std::string& out = files->output;
  auto mvd_out = output_is_mvd(*args, out);
  if (!mvd_out.ok()) return usage_error(kName, mvd_out.status().message());
  CommonEncodeOptions common;
  if (auto bad = parse_common(*args, common); !bad.empty()) return usage_error(kName, bad);
  if (Status s = refuse_existing_output(out, *args); !s.ok()) return fail(kName, s);
  StdinSpool spool;
  auto in = spool.path_for(files->inputs[0]);
  if (!in.ok()) return fail(kName, in.status());
  ReadOptions read;
  read.allow_non_finite = args->has("--allow-nonfinite");
  auto input = open_input(*in, args->value("--size"), read);
  spool.release();
  if (!input.ok()) return fail(kName, input.status());
  const Console console(*args, is_stdio(out));
  if (common.physical_bound) {
    common.bound = stored_bound(*common.physical_bound, (*input)->info());
    console.detail("--max-error-physical %.9g: %.9g in stored units (scl_slope %.9g)\n", *common.physical_bound,
                   common.bound, (*input)->info().scale_slope);
  }
  console.detail("input %s: %s x %u steps, %s\n", files->inputs[0].c_str(), to_string((*input)->info().dims).c_str(),
                 (*input)->step_count(), voxel_type_name((*input)->info().type));
  ProgressBar bar("encoding", !console.quiet());
  return *mvd_out ? encode_mvd(*args, **input, out, common, console, bar)
                  : encode_dllo(*args, **input, out, common, console, bar);
}

namespace {

// A sequence that lists its unreadable steps with why; with `fill_lost` (decode --salvage) they
// read as a fill value instead of failing.
class SalvagedSequence final : public VolumeSequence {
 public:
  SalvagedSequence(VolumeSequence& inner, bool fill_lost, double fill)
      : inner_(inner), fill_lost_(fill_lost), fill_(fill) {}
  const VolumeInfo& info() const override { return inner_.info(); }
  uint32_t step_count() const override { return inner_.step_count(); }
  Status read_step(uint32_t t, Volume& out) override {
    Status status = inner_.read_step(t, out);
    if (status.ok() || status.code() == ErrorCode::kInternal) return status;
    lost_.push_back({t, status});
    // A file of fill values alone would pass for data: with no step intact, nothing is written.
    if (!fill_lost_ || lost_.size() == step_count()) return status;
    out.reshape(info().dims, info().type);
    visit_voxel_type(info().type, [&](auto tag) {
      using T = decltype(tag);
      auto voxels = out.voxels<T>();
      std::fill(voxels.begin(), voxels.end(), static_cast<T>(fill_));
    });
    return ok_status();
  }
  struct Lost {
    uint32_t step;
    Status why;
  };
  const std::vector<Lost>& lost() const { return lost_; }

 private:
  VolumeSequence& inner_;
  bool fill_lost_;
  double fill_;
  std::vector<Lost> lost_;
};

// --fill V: a value every voxel type of the file can hold exactly.
Result<double> parse_fill(const Args& args, VoxelType type) {
  const auto text = args.value("--fill");
  if (!text) return 0.0;
  V4D_ASSIGN_OR_RETURN(double v, parse_double(*text, "--fill"));
  bool fits = true;
  visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    if constexpr (std::is_integral_v<T>) {
      fits = v == std::floor(v) && v >= double(std::numeric_limits<T>::lowest()) && v <= double(std::numeric_limits<T>::max());
    } else {
      fits = static_cast<double>(static_cast<T>(v)) == v;
    }
  });
  V4D_RETURN_ERROR_IF(!fits, ErrorCode::kInvalidArgument,
                      "--fill " + *text + " is not a " + voxel_type_name(type) + " value");
  return v;
}

// "steps 8..15, 24" from the lost steps, each run with the first error's reason.
void report_lost(const SalvagedSequence& salvaged, uint32_t first, uint32_t count, double fill) {
  const auto& lost = salvaged.lost();
  std::fprintf(stderr, "v4d decode: %zu of %u steps lost, written as %.9g:\n", lost.size(), count, fill);
  for (size_t i = 0; i < lost.size();) {
    size_t j = i;
    while (j + 1 < lost.size() && lost[j + 1].step == lost[j].step + 1) ++j;
    const uint32_t a = first + lost[i].step, b = first + lost[j].step;
    if (a == b) std::fprintf(stderr, "  step %u: %s\n", a, lost[i].why.to_string().c_str());
    else std::fprintf(stderr, "  steps %u..%u: %s\n", a, b, lost[i].why.to_string().c_str());
    i = j + 1;
  }
}

// The decode's destination: OUT (or -o), or --raw OUT.
struct DecodeTarget {
  std::string input, output;
  bool raw = false;
};

Result<DecodeTarget> parse_decode_target(const Args& args) {
  DecodeTarget target;
  if (const auto raw = args.value("--raw")) {
    V4D_RETURN_ERROR_IF(args.positional().size() != 1 || !args.has("--time") || args.has("--output"),
                        ErrorCode::kInvalidArgument, "--raw OUT takes IN and --time T, no other OUT");
    V4D_RETURN_ERROR_IF(args.has("--salvage"), ErrorCode::kInvalidArgument, "--salvage is for sequence output");
    return DecodeTarget{args.positional()[0], *raw, true};
  }
  V4D_ASSIGN_OR_RETURN(InputsAndOutput files, split_inputs_and_output(args, 1, "IN (.mvd or .dllo) and OUT"));
  target.input = files.inputs[0];
  target.output = files.output;
  V4D_RETURN_IF_ERROR(check_sequence_output(target.output));
  V4D_RETURN_ERROR_IF(!is_stdio(target.input) && !is_mvd_path(target.input) && !is_dllo_path(target.input),
                      ErrorCode::kInvalidArgument, "the input must end in .mvd or .dllo (or be -)");
  V4D_RETURN_ERROR_IF(args.has("--fill") && !args.has("--salvage"), ErrorCode::kInvalidArgument,
                      "--fill is for --salvage");
  return target;
}

}  // namespace

int run_decode(int argc, char** argv) {
  constexpr const char* kName = "decode";
  auto args = Args::parse(argc, argv, {"--time", "--range", "--raw", "--output", "--fill"},
                          {"--sync", "--strict", "--force", "--quiet", "--verbose", "--salvage"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  auto target = parse_decode_target(*args);
  if (!target.ok()) return usage_error(kName, target.status().message());
  if (Status s = refuse_existing_output(target->output, *args); !s.ok()) return fail(kName, s);
  StdinSpool spool;
  auto in = spool.path_for(target->input);
  if (!in.ok()) return fail(kName, in.status());
  if (!is_mvd_path(*in) && !is_dllo_path(*in)) {
    return fail(kName, Status(ErrorCode::kCorrupt, "standard input is not an MVD or DLLO file", 0));
  }
  auto input = open_coded(*in, 0, args->has("--strict"));
  spool.release();
  if (!input.ok()) return fail(kName, input.status());
  auto span = parse_step_span(*args, (*input)->step_count());
  if (!span.ok()) return step_span_error(kName, span.status());
  if (target->raw) {  // the conformance protocol: one step's voxels, nothing else
    Volume volume;
    if (Status s = (*input)->read_step(span->first, volume); !s.ok()) return fail(kName, s);
    if (Status s = write_file_atomically(target->output, volume.bytes()); !s.ok()) return fail(kName, s);
    return kExitOk;
  }
  auto fill = parse_fill(*args, (*input)->info().type);
  if (!fill.ok()) return usage_error(kName, fill.status().message());
  const Console console(*args, is_stdio(target->output));
  console.detail("input %s: %s x %u steps, %s; writing steps %u..%u\n", target->input.c_str(),
                 to_string((*input)->info().dims).c_str(), (*input)->step_count(),
                 voxel_type_name((*input)->info().type), span->first, span->first + span->count - 1);
  ProgressBar bar("decoding", !console.quiet());
  StepRange range(**input, span->first, span->count);
  SalvagedSequence salvaged(range, args->has("--salvage"), *fill);
  ReadAheadSequence ahead(salvaged);  // decode step t + 1 while step t is written
  if (Status s = write_sequence_output(ahead, target->output, bar); !s.ok()) {
    if (salvaged.lost().size() == span->count) return fail(kName, s.with_context("no step intact, nothing written"));
    if (salvaged.lost().empty() || args->has("--salvage")) return fail(kName, s);
    return fail(kName, s.with_context("nothing written (--salvage writes the intact steps, lost ones filled)"));
  }
  const char* written = output_name(target->output);
  if (!salvaged.lost().empty()) {
    report_lost(salvaged, span->first, span->count, *fill);
    std::fprintf(stderr, "v4d decode: wrote %s with the intact steps\n", written);
    return kExitFailure;
  }
  console.info("wrote %s: steps %u..%u\n", written, span->first, span->first + span->count - 1);
  return kExitOk;
}

namespace {

// Each GOV's outcome and the count of intact steps; with --quiet only the exit status says.
template <class Report>
int print_report(const Report& report, const Args& args) {
  const int exit = report.ok() ? kExitOk : kExitFailure;
  if (args.has("--quiet")) return exit;
  const auto& info = report.info;
  if (info.index_rebuilt) std::printf("footer or GOV index missing or damaged: GOVs found by scanning\n");
  for (const auto& g : report.govs) {
    std::printf("GOV steps %u..%u at byte %llu: %s\n", g.gov.first_step, g.gov.first_step + g.gov.step_count - 1,
                static_cast<unsigned long long>(g.gov.offset), g.status.ok() ? "ok" : g.status.to_string().c_str());
  }
  std::printf("%u of %u steps intact: %s\n", report.intact_steps, info.step_count, report.ok() ? "ok" : "DAMAGED");
  return exit;
}

}  // namespace

int run_verify(int argc, char** argv) {
  constexpr const char* kName = "verify";
  auto args = Args::parse(argc, argv, {}, {"--strict", "--quiet"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (args->positional().size() != 1) return usage_error(kName, "expected one FILE (.mvd or .dllo)");
  const std::string& path = args->positional()[0];
  if (!is_mvd_path(path) && !is_dllo_path(path)) return usage_error(kName, "the file must end in .mvd or .dllo");
  ProgressBar bar("verifying", !args->has("--quiet"));
  const auto progress = [&bar](uint32_t done, uint32_t total) { bar.update(done, total); };
  if (is_dllo_path(path)) {
    dllo::ReaderOptions options;
    options.strict = args->has("--strict");
    auto report = dllo::verify(path, options, progress);
    if (!report.ok()) return fail(kName, report.status());
    return print_report(*report, *args);
  }
  mvd::ReaderOptions options;
  options.strict = args->has("--strict");
  auto report = mvd::verify(path, options, progress);
  if (!report.ok()) return fail(kName, report.status());
  return print_report(*report, *args);
}

}  // namespace v4d::cli
