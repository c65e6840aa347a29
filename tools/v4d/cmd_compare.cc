// v4d compare: how far apart two renderings are, as the thesis measures images (E_A, E_T, max
// pixel error) and as codec papers do (PSNR over R, G, B); with --diff, the difference image the
// thesis shows beside its renders.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <span>

#include "args.h"
#include "command_io.h"
#include "commands.h"
#include "v4d/image_io.h"
#include "v4d/metrics.h"

namespace v4d::cli {
namespace {

constexpr const char* kName = "compare";

// PSNR over the R, G, B channels with peak 255: 20·log10(255/RMSE) = 10·log10(255²/MSE), +inf
// when identical. Alpha is left out, as image_error leaves it out.
double rgb_psnr_db(const ImageRgba8& ref, const ImageRgba8& test) {
  ErrorAccumulator acc;
  for (size_t p = 0; p < ref.pixels.size(); p += 4) {
    acc.add(std::span<const uint8_t>(&ref.pixels[p], 3),
            std::span<const uint8_t>(&test.pixels[p], 3));
  }
  return acc.stats(255.0).psnr_db;
}

// The difference image: per pixel and channel |A − B| over R, G, B, scaled so that the largest
// difference anywhere in the image maps to 255 (gain 255 / max, rounded to nearest), opaque.
// Identical images give black (gain 1). Stretching to the maximum, rather than a fixed gain, makes
// a difference of one level as visible as one of a hundred; `gain` says by how much it stretched.
ImageRgba8 difference_image(const ImageRgba8& a, const ImageRgba8& b, double& gain) {
  ImageRgba8 diff(a.width, a.height);
  unsigned max = 0;
  for (size_t p = 0; p < a.pixels.size(); ++p) {
    if (p % 4 != 3) max = std::max<unsigned>(max, std::abs(int(a.pixels[p]) - int(b.pixels[p])));
  }
  gain = max == 0 ? 1.0 : 255.0 / max;
  for (size_t p = 0; p < a.pixels.size(); ++p) {
    const unsigned d = std::abs(int(a.pixels[p]) - int(b.pixels[p]));
    diff.pixels[p] = p % 4 == 3 ? 255 : max == 0 ? 0 : static_cast<uint8_t>((d * 255 + max / 2) / max);
  }
  return diff;
}

}  // namespace

int run_compare(int argc, char** argv) {
  auto args = Args::parse(argc, argv, {"--threshold", "--diff"}, {"--json", "--force"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (args->positional().size() != 2) return usage_error(kName, "expected A.png and B.png");
  double threshold = 5.0;
  if (auto t = args->value("--threshold")) {
    auto v = parse_double(*t, "--threshold");
    if (!v.ok() || *v < 0) return usage_error(kName, "--threshold takes a number ≥ 0");
    threshold = *v;
  }
  if (auto diff_path = args->value("--diff")) {
    if (Status s = refuse_existing_output(*diff_path, *args); !s.ok()) return fail(kName, s);
  }
  auto a = read_png(args->positional()[0]);
  if (!a.ok()) return fail(kName, a.status());
  auto b = read_png(args->positional()[1]);
  if (!b.ok()) return fail(kName, b.status());
  // image_error refuses images of different sizes with both sizes in the message.
  auto err = image_error(*a, *b, threshold);
  if (!err.ok()) return fail(kName, err.status());
  const double psnr = rgb_psnr_db(*a, *b);
  double diff_gain = 0;
  if (auto diff_path = args->value("--diff")) {
    if (auto s = write_png(difference_image(*a, *b, diff_gain), *diff_path); !s.ok()) return fail(kName, s);
  }

  if (args->has("--json")) {
    nlohmann::json j;
    j["e_a"] = err->e_a;
    j["e_t"] = err->e_t;
    j["threshold"] = threshold;
    j["max_pixel_error"] = err->max_pixel_error;
    j["psnr_db"] = std::isinf(psnr) ? nlohmann::json(nullptr) : nlohmann::json(psnr);
    j["width"] = a->width;
    j["height"] = a->height;
    if (args->has("--diff")) j["diff_gain"] = diff_gain;
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  char psnr_text[32];
  if (std::isinf(psnr)) {
    std::snprintf(psnr_text, sizeof psnr_text, "inf");
  } else {
    std::snprintf(psnr_text, sizeof psnr_text, "%.2f", psnr);
  }
  std::printf("E_A %.4g  E_T %.4g  max_D %.4g  PSNR %s dB  (%ux%u)\n", err->e_a, err->e_t,
              err->max_pixel_error, psnr_text, a->width, a->height);
  if (auto diff_path = args->value("--diff")) std::printf("wrote %s: |A - B| x %.4g\n", diff_path->c_str(), diff_gain);
  return kExitOk;
}

}  // namespace v4d::cli
