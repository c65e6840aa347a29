#include <cstdio>
#include <string>

#include "args.h"
#include "commands.h"
#include "v4d/image_io.h"
#include "v4d/metrics.h"
#include "sequence_input.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {
namespace {

bool is_png(const std::string& path) { return path.size() > 4 && path.ends_with(".png"); }

void print_stats(const char* label, const ErrorStats& s) {
  std::printf("%-8s max_abs %-12.6g rmse %-12.6g psnr %.3f dB\n", label, s.max_abs_error, s.rmse,
              s.psnr_db);
}

int compare_images(const Args& args) {
  constexpr const char* kName = "metrics";
  double threshold = 5.0;
  if (auto t = args.value("--threshold")) {
    auto v = parse_double(*t, "--threshold");
    if (!v.ok()) return usage_error(kName, v.status().message());
    threshold = *v;
  }
  auto ref = read_png(args.positional()[0]);
  if (!ref.ok()) return fail(kName, ref.status());
  auto test = read_png(args.positional()[1]);
  if (!test.ok()) return fail(kName, test.status());
  auto err = image_error(*ref, *test, threshold);
  if (!err.ok()) return fail(kName, err.status());
  std::printf("E_A %.6g  E_T %.6g (T = %g)  max pixel error %.6g\n", err->e_a, err->e_t, threshold,
              err->max_pixel_error);
  return kExitOk;
}

}  // namespace

int run_metrics(int argc, char** argv) {
  constexpr const char* kName = "metrics";
  auto args = Args::parse(argc, argv, {"--peak", "--max-error", "--threshold", "--size"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (args->positional().size() != 2) return usage_error(kName, "expected REF and TEST");
  if (is_png(args->positional()[0]) && is_png(args->positional()[1])) return compare_images(*args);

  double peak = 0;
  if (auto p = args->value("--peak")) {
    auto v = parse_double(*p, "--peak");
    if (!v.ok() || *v <= 0) return usage_error(kName, "--peak takes a positive number");
    peak = *v;
  }
  std::optional<double> max_error;
  if (auto e = args->value("--max-error")) {
    auto v = parse_double(*e, "--max-error");
    if (!v.ok() || *v < 0) return usage_error(kName, "--max-error takes a number ≥ 0");
    max_error = *v;
  }
  auto ref = open_input(args->positional()[0], args->value("--size"));
  if (!ref.ok()) return fail(kName, ref.status());
  auto test = open_input(args->positional()[1], args->value("--size"));
  if (!test.ok()) return fail(kName, test.status());
  if ((*ref)->step_count() != (*test)->step_count()) {
    return fail(kName, Status(ErrorCode::kInvalidArgument,
                              "step counts differ: " + std::to_string((*ref)->step_count()) +
                                  " vs " + std::to_string((*test)->step_count())));
  }
  ErrorAccumulator all;
  Volume a, b;
  for (uint32_t t = 0; t < (*ref)->step_count(); ++t) {
    if (Status s = (*ref)->read_step(t, a); !s.ok()) return fail(kName, s);
    if (Status s = (*test)->read_step(t, b); !s.ok()) return fail(kName, s);
    ErrorAccumulator step;
    if (Status s = step.add(a, b); !s.ok()) return fail(kName, s);
    (void)all.add(a, b);
    print_stats(("step " + std::to_string(t)).c_str(), step.stats(peak));
  }
  const ErrorStats total = all.stats(peak);
  print_stats("all", total);
  std::printf("reference range %.9g .. %.9g\n", total.ref_min, total.ref_max);
  if (max_error && total.max_abs_error > *max_error) {
    std::fprintf(stderr, "v4d metrics: max abs error %.9g exceeds %.9g\n", total.max_abs_error,
                 *max_error);
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace v4d::cli
