// v4d demo: the whole job in one command. Builds a phantom series, encodes it to MVD and DLLO
// (lossless and within 1 % of full scale), decodes it back, renders every step with the reference
// ray-caster (regular ray casting of the original beside playback of the 1 % MVD file with
// partial-image reuse), prints a small table of sizes, ratios, errors and timings, and writes a
// contact sheet a person can look at.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "args.h"
#include "commands.h"
#include "dllo/encoder.h"
#include "dllo/reader.h"
#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "render/brick_source.h"
#include "render/playback.h"
#include "render/ray_caster.h"
#include "v4d/atomic_file.h"
#include "v4d/byte_source.h"
#include "v4d/image_io.h"
#include "v4d/image_text.h"
#include "v4d/metrics.h"
#include "v4d/phantom.h"

namespace v4d::cli {
namespace {

constexpr const char* kName = "demo";

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

struct Row {
  std::string file, mode;
  uint64_t bytes = 0;
  double max_abs = 0, psnr = 0, encode_ms = 0, decode_ms = 0;
};

// Decodes every step of an encoded file, timing it, and measures it against the original.
template <class Reader>
Status decode_and_measure(std::vector<uint8_t> bytes, InMemorySequence& original, Row& row) {
  auto start = Clock::now();
  V4D_ASSIGN_OR_RETURN(auto reader, Reader::open(make_memory_source(std::move(bytes))));
  row.decode_ms = ms_since(start);
  ErrorAccumulator error;
  Volume volume;
  for (uint32_t t = 0; t < original.step_count(); ++t) {
    start = Clock::now();
    V4D_RETURN_IF_ERROR(reader->next().status());
    V4D_RETURN_IF_ERROR(reader->reconstruct(volume));
    row.decode_ms += ms_since(start);  // the comparison is not decoding
    V4D_RETURN_IF_ERROR(error.add(original.step(t), volume));
  }
  const ErrorStats stats = error.stats(phantom_full_scale(original.info().type));
  row.max_abs = stats.max_abs_error;
  row.psnr = stats.psnr_db;
  return Status();
}

// The contact sheet of `rows` rows of `columns` tiles (steps 0, 1, ...), labelled: each column's
// step above the first row, each row's name in a band above it. Fails, leaving the labels to the
// caller's legend, when the font cannot be had (v4d::default_label_font).
Result<ImageRgba8> labelled_contact_sheet(const std::vector<ImageRgba8>& tiles, uint32_t columns,
                                          const std::vector<std::string>& row_names) {
  constexpr uint32_t kGap = 4;  // contact_sheet's default
  constexpr std::array<uint8_t, 4> kBackground = {32, 32, 32, 255}, kText = {235, 235, 235, 255};
  const uint32_t cell_w = tiles.front().width, cell_h = tiles.front().height;
  const uint32_t text_px = std::clamp<uint32_t>(cell_h / 16, 12, 32);
  V4D_ASSIGN_OR_RETURN(auto line, measure_text("t = 0", text_px));
  const uint32_t band = line[1] + kGap;
  std::vector<ImageRgba8> row_sheets;
  uint32_t width = 0;
  for (size_t r = 0; r < row_names.size(); ++r) {
    const auto first = tiles.begin() + std::min(tiles.size(), r * columns);
    row_sheets.push_back(contact_sheet({first, first + std::min<size_t>(columns, tiles.end() - first)}, columns, kGap));
    V4D_ASSIGN_OR_RETURN(auto name, measure_text(row_names[r], text_px));
    width = std::max({width, row_sheets.back().width, name[0] + 2 * kGap});
  }
  uint32_t height = band;
  for (const ImageRgba8& s : row_sheets) height += band + s.height - kGap;  // the label band replaces the top gap
  ImageRgba8 sheet(width, height);
  for (size_t p = 0; p < sheet.pixels.size(); p += 4) std::copy(kBackground.begin(), kBackground.end(), sheet.pixels.begin() + p);
  for (uint32_t c = 0; c < columns; ++c) {
    // "t = 12" over a cell wide enough for it, else the number alone.
    std::string label = "t = " + std::to_string(c);
    V4D_ASSIGN_OR_RETURN(auto size, measure_text(label, text_px));
    if (size[0] + kGap > cell_w) {
      label = std::to_string(c);
      V4D_ASSIGN_OR_RETURN(size, measure_text(label, text_px));
    }
    const int32_t x = int32_t(kGap + c * (cell_w + kGap) + cell_w / 2) - int32_t(size[0] / 2);
    V4D_RETURN_IF_ERROR(draw_text(sheet, x, int32_t(kGap / 2), label, text_px, kText));
  }
  uint32_t y = band;
  for (size_t r = 0; r < row_sheets.size(); ++r) {
    V4D_RETURN_IF_ERROR(draw_text(sheet, int32_t(kGap), int32_t(y + kGap / 2), row_names[r], text_px, kText));
    y += band;
    const ImageRgba8& s = row_sheets[r];
    for (uint32_t sy = kGap; sy < s.height; ++sy, ++y) std::copy(s.at(0, sy), s.at(0, sy) + size_t{4} * s.width, sheet.at(0, y));
  }
  return sheet;
}

}  // namespace

int run_demo(int argc, char** argv) {
  auto args = Args::parse(argc, argv, {"--out", "--size", "--phantom", "--image", "--noise"}, {});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (!args->positional().empty()) return usage_error(kName, "takes no positional arguments");
  const std::filesystem::path out = args->value("--out").value_or("v4d-demo");
  PhantomOptions phantom;
  phantom.dims = {128, 128, 64};
  phantom.steps = 8;
  if (auto name = args->value("--phantom")) {
    auto kind = parse_phantom_kind(*name);
    if (!kind.ok()) return usage_error(kName, kind.status().message());
    phantom.kind = *kind;
  }
  if (auto size = args->value("--size")) {
    auto list = parse_uint_list(*size, "--size");
    if (!list.ok() || list->size() != 4) return usage_error(kName, "--size takes X,Y,Z,T");
    phantom.dims = {(*list)[0], (*list)[1], (*list)[2]};
    phantom.steps = (*list)[3];
  }
  if (auto noise = args->value("--noise")) {
    auto sigma = parse_double(*noise, "--noise");
    if (!sigma.ok() || !(*sigma >= 0)) return usage_error(kName, "--noise takes a sigma ≥ 0 (a fraction of full scale)");
    phantom.noise = *sigma;
  }
  uint32_t image_size = 256;
  if (auto s = args->value("--image")) {
    auto v = parse_uint(*s, "--image");
    if (!v.ok() || *v < 16 || *v > 4096) return usage_error(kName, "--image takes 16..4096 (pixels per side)");
    image_size = static_cast<uint32_t>(*v);
  }

  auto generated = make_phantom(phantom);
  if (!generated.ok()) return fail(kName, generated.status());
  auto all = read_all(**generated);
  if (!all.ok()) return fail(kName, all.status());
  InMemorySequence& original = **all;
  const VolumeInfo& info = original.info();
  const uint64_t raw = info.volume_bytes() * original.step_count();
  const double bound = std::floor(0.01 * phantom_full_scale(info.type));
  std::printf("v4d demo: %s phantom, %s x %u steps, %s, %.1f MB raw; lossy bound: max-abs %.0f (1 %% of full scale)\n\n",
              phantom_kind_name(phantom.kind), to_string(info.dims).c_str(), original.step_count(), voxel_type_name(info.type),
              raw / 1e6, bound);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return fail(kName, Status(ErrorCode::kIoError, "cannot create " + out.string() + ": " + ec.message()));

  std::vector<Row> rows;
  std::vector<uint8_t> mvd_lossy;
  for (const bool lossy : {false, true}) {
    for (const char* format : {"mvd", "dllo"}) {
      const bool is_mvd = std::string(format) == "mvd";
      Row row;
      row.mode = lossy ? "max-abs 1 %" : "lossless";
      row.file = std::string(phantom_kind_name(phantom.kind)) + (lossy ? "-1pct." : "-lossless.") + format;
      const auto start = Clock::now();
      Result<std::vector<uint8_t>> bytes = Status(ErrorCode::kInternal, "unset");
      if (is_mvd) {
        mvd::EncoderOptions o;
        o.mode = lossy ? mvd::ErrorMode::kMaxAbs : mvd::ErrorMode::kLossless;
        o.error_bound = lossy ? bound : 0;
        bytes = mvd::encode_to_memory(original, o);
      } else {
        dllo::EncoderOptions o;
        o.mode = lossy ? dllo::ErrorMode::kMaxAbs : dllo::ErrorMode::kLossless;
        o.error_bound = lossy ? bound : 0;
        bytes = dllo::encode_to_memory(original, o);
      }
      row.encode_ms = ms_since(start);
      if (!bytes.ok()) return fail(kName, bytes.status());
      row.bytes = bytes->size();
      auto written = write_file_atomically(out / row.file, *bytes);
      if (!written.ok()) return fail(kName, written);
      if (lossy && is_mvd) mvd_lossy = *bytes;
      const Status measured = is_mvd ? decode_and_measure<mvd::Reader>(*bytes, original, row)
                                                           : decode_and_measure<dllo::Reader>(*bytes, original, row);
      if (!measured.ok()) return fail(kName, measured);
      rows.push_back(row);
    }
  }
  std::printf("| file | mode | bytes | ratio | max abs error | PSNR dB | encode MB/s | decode MB/s |\n");
  std::printf("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (const Row& r : rows) {
    std::printf("| %s | %s | %llu | %.2f | %.0f | %s | %.0f | %.0f |\n", r.file.c_str(), r.mode.c_str(),
                static_cast<unsigned long long>(r.bytes), double(raw) / r.bytes, r.max_abs,
                std::isinf(r.psnr) ? "inf" : std::to_string(static_cast<int>(std::round(r.psnr))).c_str(),
                raw / 1e3 / r.encode_ms, raw / 1e3 / r.decode_ms);
  }

  // Rendering: the original with the regular ray-caster, the 1 % MVD file played back with reuse.
  render::RenderSettings settings;
  settings.camera.width = settings.camera.height = image_size;
  settings.camera.zoom = 1.5;  // the phantoms' bodies fill about two thirds of their bounding sphere
  auto tf = render::preset_transfer_function("vessels", 0, phantom_full_scale(info.type));
  if (!tf.ok()) return fail(kName, tf.status());
  settings.tf = *tf;
  std::vector<ImageRgba8> regular;
  double regular_ms = 0;
  render::RegularRayCaster regular_caster;
  for (uint32_t t = 0; t < original.step_count(); ++t) {
    const auto start = Clock::now();
    auto image = regular_caster.render(original.step(t), info, settings);
    regular_ms += ms_since(start);
    if (!image.ok()) return fail(kName, image.status());
    regular.push_back(to_rgba8(*image));
  }
  auto reader = mvd::Reader::open(make_memory_source(mvd_lossy));
  if (!reader.ok()) return fail(kName, reader.status());
  auto spare = mvd::Reader::open(make_memory_source(mvd_lossy));  // decodes GOV starts ahead, as `v4d render` does
  auto source = render::mvd_brick_source(std::move(*reader), spare.ok() ? std::move(*spare) : nullptr);
  render::RayCaster caster;
  std::vector<ImageRgba8> played;
  double played_ms = 0, first_ms = 0, worst_e_a = 0, inter_e_a = 0;
  uint64_t recast_later = 0;  // pixels cast again after the first step
  auto status = render::play(*source, caster, settings, 0, original.step_count(),
                             [&](const render::BrickFrame& frame, const ImageRgbaF& image, const render::PlaybackTiming& timing) {
                               played_ms += timing.render_ms + timing.decode_ms;
                               if (frame.step == 0) first_ms = timing.render_ms + timing.decode_ms;
                               if (frame.step > 0) recast_later += caster.last_stats().pixels_rendered;
                               played.push_back(to_rgba8(image));
                               auto e = image_error(regular[frame.step], played.back());
                               if (e.ok()) worst_e_a = std::max(worst_e_a, e->e_a);
                               if (frame.step > 0) {
                                 auto step = image_error(regular[frame.step - 1], regular[frame.step]);
                                 if (step.ok()) inter_e_a += step->e_a / (original.step_count() - 1);
                               }
                               return Status();
                             });
  if (!status.ok()) return fail(kName, status);
  const uint32_t n = original.step_count();
  std::printf("\nrendering %ux%u, 'vessels' TF, orthographic, shaded:\n", image_size, image_size);
  std::printf("  regular ray-caster on the original: %.0f ms/step\n", regular_ms / n);
  std::printf("  MVD 1 %% played back with partial-image reuse: %.0f ms/step (first %.0f ms, later %.0f ms), decoding included\n",
              played_ms / n, first_ms, n > 1 ? (played_ms - first_ms) / (n - 1) : 0.0);
  if (n > 1) {
    // Reuse saves only the pixels whose rays pass near no change. Noise that changes every block
    // at the bound (as the phantoms' default noise does at the default size) leaves none, and the
    // cycle is then a whole render plus the decode: say so rather than leave the figure
    // unexplained.
    const double recast = 100.0 * double(recast_later) / (double(image_size) * image_size * (n - 1));
    const char* why = recast < 99.5 ? ""
                      : phantom.noise != 0 ? ":\n    at this bound the phantom's noise can change every block; --noise 0 shows what reuse saves"
                                           : ":\n    every ray passed near a change from step to step";
    std::printf("  after the first step, %.0f %% of the pixels were cast again (rays passing near a change)%s\n", recast, why);
  }
  std::printf("  image error E_A against the regular images: at most %.1f (steps differ from each other by %.1f)\n", worst_e_a,
              inter_e_a);
  std::vector<ImageRgba8> sheet = regular;
  sheet.insert(sheet.end(), played.begin(), played.end());
  const auto sheet_path = out / "contact_sheet.png";
  auto labelled = labelled_contact_sheet(sheet, n, {"original, regular ray-caster", "MVD 1 %, partial-image reuse"});
  if (auto s = write_png(labelled.ok() ? *labelled : contact_sheet(sheet, n), sheet_path); !s.ok()) return fail(kName, s);
  if (!labelled.ok()) std::printf("\nlabels left out of the contact sheet: %s\n", labelled.status().message().c_str());
  std::printf("\nwrote %s (top row: the original, regular ray-caster; bottom row: MVD 1 %% with reuse) and the\n"
              "encoded files in %s/\n", sheet_path.c_str(), out.c_str());
  return kExitOk;
}

}  // namespace v4d::cli
