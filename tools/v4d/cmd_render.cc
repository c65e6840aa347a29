// v4d render: images of a 4D file's steps with the reference ray-caster (spec/rendering.md).
// MVD and DLLO files play back as brick frames, re-rendering only what changed between steps;
// any other input (NIfTI, raw + JSON, a phantom) plays back as dense volumes; --regular renders
// every step with the regular ray-caster baseline instead.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "args.h"
#include "command_io.h"
#include "commands.h"
#include "progress_bar.h"
#include "render/brick_source.h"
#include "render/playback.h"
#include "render/plugin_loader.h"
#include "render/ray_caster.h"
#include "sequence_input.h"
#include "v4d/image_io.h"

namespace v4d::cli {
namespace {

constexpr const char* kName = "render";

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The smallest and largest voxel value of a volume (NaN ignored).
std::array<double, 2> value_range(const Volume& volume) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  visit_voxel_type(volume.type(), [&](auto tag) {
    using T = decltype(tag);
    for (T v : volume.voxels<T>()) {
      const double d = static_cast<double>(v);
      if (d == d) lo = std::min(lo, d), hi = std::max(hi, d);
    }
  });
  if (!(hi > lo)) hi = lo + 1;
  return {lo, hi};
}

// regular: for the regular ray-caster, which draws every step afresh: a dense input's steps are
// not compared.
Result<std::unique_ptr<render::BrickSource>> open_source(const std::string& input, const std::optional<std::string>& size,
                                                         bool regular = false) {
  if (is_mvd_path(input) || is_dllo_path(input)) return render::open_brick_source(input);
  V4D_ASSIGN_OR_RETURN(auto sequence, open_input(input, size));
  return render::dense_brick_source(std::move(sequence), !regular);
}

Status parse_camera(const Args& args, render::Camera& camera) {
  if (auto size = args.value("--size")) {
    const auto x = size->find('x');
    if (x == std::string::npos) return Status(ErrorCode::kInvalidArgument, "--size takes WxH");
    V4D_ASSIGN_OR_RETURN(uint64_t w, parse_uint(size->substr(0, x), "--size"));
    V4D_ASSIGN_OR_RETURN(uint64_t h, parse_uint(size->substr(x + 1), "--size"));
    if (w < 1 || h < 1 || w > 16384 || h > 16384) return Status(ErrorCode::kInvalidArgument, "--size: 1..16384 per side");
    camera.width = static_cast<uint32_t>(w);
    camera.height = static_cast<uint32_t>(h);
  }
  if (auto v = args.value("--azimuth")) {
    V4D_ASSIGN_OR_RETURN(camera.azimuth, parse_double(*v, "--azimuth"));
  }
  if (auto v = args.value("--elevation")) {
    V4D_ASSIGN_OR_RETURN(camera.elevation, parse_double(*v, "--elevation"));
  }
  if (auto v = args.value("--zoom")) {
    V4D_ASSIGN_OR_RETURN(camera.zoom, parse_double(*v, "--zoom"));
  }
  if (auto v = args.value("--sample-distance")) {
    V4D_ASSIGN_OR_RETURN(camera.sample_distance, parse_double(*v, "--sample-distance"));
  }
  if (auto v = args.value("--perspective")) {
    camera.projection = render::Projection::kPerspective;
    V4D_ASSIGN_OR_RETURN(camera.fov_degrees, parse_double(*v, "--perspective"));
  }
  return camera.validate();
}

// Where step t's image goes: OUT itself for one step; OUT/step_0007.png when OUT is a folder.
Result<std::filesystem::path> frame_path(const std::string& out, uint32_t step, uint32_t count) {
  const bool folder = !out.empty() && (out.back() == '/' || std::filesystem::is_directory(out));
  if (!folder) {
    if (count > 1) return Status(ErrorCode::kInvalidArgument, "--out: several steps need a folder (end it with '/')");
    return std::filesystem::path(out);
  }
  char name[32];
  std::snprintf(name, sizeof(name), "step_%04u.png", step);
  return std::filesystem::path(out) / name;
}

// A transfer function named on the command line: a JSON file, "auto" (fitted to the value
// histogram of step `step` of `source`: render::fitted_transfer_function), or a preset over that
// step's value range. kNotFound for a name that is none of these (a usage error).
Result<render::TransferFunction> resolve_tf(const std::string& name, render::BrickSource& source, uint32_t step) {
  if (std::filesystem::exists(name) || name.ends_with(".json")) return render::read_transfer_function(name);
  const auto& presets = render::preset_names();
  if (name != "auto" && std::find(presets.begin(), presets.end(), name) == presets.end()) {
    return Status(ErrorCode::kNotFound, "unknown transfer function preset '" + name +
                                            "' (auto, grey, ct-bone, mri-soft, vessels, or a .json file)");
  }
  V4D_RETURN_IF_ERROR(source.seek(step));
  V4D_ASSIGN_OR_RETURN(const render::BrickFrame* frame, source.next());
  if (name == "auto") return render::fitted_transfer_function(*frame->volume);
  const auto r = value_range(*frame->volume);
  return render::preset_transfer_function(name, r[0], r[1]);
}

// Every image the command would write, checked before any is rendered: an existing one is left
// alone unless --force.
Status refuse_existing_images(const Args& args, const std::optional<std::string>& out,
                              const std::optional<std::string>& sheet, const StepSpan& span) {
  for (uint32_t t = 0; out && t < span.count; ++t) {
    V4D_ASSIGN_OR_RETURN(auto path, frame_path(*out, span.first + t, span.count));
    V4D_RETURN_IF_ERROR(refuse_existing_output(path.string(), args));
  }
  return sheet ? refuse_existing_output(*sheet, args) : ok_status();
}

Status write_image(const ImageRgbaF& image, const std::filesystem::path& path) {
  if (path.extension() == ".exr") return write_exr(image, path, ExrPixelType::kFloat);
  if (path.extension() == ".png") return write_png(to_rgba8(image), path);
  return Status(ErrorCode::kInvalidArgument, path.string() + ": images are .png or .exr");
}

// Each plugin that could not be used, on stderr: an error, but one that stops only a command
// that needed it.
void report_plugin_problems(const std::vector<render::PluginProblem>& problems) {
  for (const auto& p : problems) std::fprintf(stderr, "v4d %s: plugin %s: %s\n", kName, p.file.c_str(), p.reason.c_str());
}

// --list-renderers: every renderer with where it comes from; exit 1 when a plugin failed.
int list_renderers(bool verbose) {
  const auto folders = render::plugin_folders();
  if (verbose) {
    for (const auto& folder : folders) std::fprintf(stderr, "v4d %s: plugin folder %s\n", kName, folder.c_str());
  }
  const auto problems = render::load_renderer_plugins(folders);
  for (const auto& r : render::registered_renderers()) {
    std::printf("%-12s %-9s %s\n", r.name.c_str(), r.plugin.empty() ? "built-in" : "plugin",
                r.plugin.empty() ? "(the v4d tool)" : r.plugin.c_str());
  }
  report_plugin_problems(problems);
  return problems.empty() ? kExitOk : kExitFailure;
}

// The renderer named NAME: plugins are loaded only for a name the tool does not hold, so that a
// broken plugin never disturbs a render with the built-in ray-caster.
Result<std::unique_ptr<render::Renderer>> named_renderer(const std::string& name) {
  const auto held = render::renderer_names();
  if (std::find(held.begin(), held.end(), name) == held.end()) {
    report_plugin_problems(render::load_renderer_plugins(render::plugin_folders()));
  }
  auto renderer = render::make_renderer(name);
  if (renderer.ok() || renderer.status().code() != ErrorCode::kNotFound) return renderer;
  std::string known;
  for (const auto& n : render::renderer_names()) known += (known.empty() ? "" : ", ") + n;
  return Status(ErrorCode::kNotFound, renderer.status().message() + " (known: " + known + "; see v4d render --list-renderers)");
}

}  // namespace

int run_render(int argc, char** argv) {
  auto args = Args::parse(argc, argv,
                          {"--time", "--range", "--size", "--azimuth", "--elevation", "--zoom", "--perspective", "--tf",
                           "--mode", "--out", "--output", "--contact-sheet", "--threads", "--sample-distance", "--ert", "--renderer",
                           "--phantom-size", "--block", "--repeat", "--tau", "--fuse", "--fuse-tf", "--fuse-weights"},
                          {"--regular", "--no-reuse", "--print-tf", "--quiet", "--verbose", "--force", "--list-renderers"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (args->has("--list-renderers")) {
    if (!args->positional().empty()) return usage_error(kName, "--list-renderers takes no input");
    return list_renderers(args->has("--verbose"));
  }
  if (args->positional().size() != 1) return usage_error(kName, "expected one input");
  const std::string input = args->positional()[0];

  render::RenderSettings settings;
  if (auto status = parse_camera(*args, settings.camera); !status.ok()) return usage_error(kName, status.message());
  if (auto mode = args->value("--mode")) {
    if (*mode == "mip") settings.mode = render::RenderMode::kMip;
    else if (*mode != "composite") return usage_error(kName, "--mode is composite or mip");
  }
  if (auto ert = args->value("--ert")) {
    auto v = parse_double(*ert, "--ert");
    if (!v.ok() || !(*v > 0 && *v <= 1)) return usage_error(kName, "--ert takes a threshold in (0, 1]");
    settings.ert_threshold = *v;
  }
  if (auto tau = args->value("--tau")) {
    auto v = parse_double(*tau, "--tau");
    if (!v.ok() || !(*v >= 0)) return usage_error(kName, "--tau takes a variance ≥ 0 (stored units squared)");
    settings.tau = *v;
  }
  std::unique_ptr<ThreadPool> pool;
  if (auto n = args->value("--threads")) {
    auto v = parse_uint(*n, "--threads");
    if (!v.ok() || *v < 1 || *v > 256) return usage_error(kName, "--threads takes 1..256");
    pool = std::make_unique<ThreadPool>(static_cast<unsigned>(*v));
    settings.pool = pool.get();
  }
  render::RayCasterOptions caster_options;
  if (auto b = args->value("--block")) {
    auto v = parse_uint(*b, "--block");
    if (!v.ok() || *v < 8 || *v > 256 || *v % 8 != 0) return usage_error(kName, "--block takes a multiple of 8 in 8..256");
    caster_options.block_edge = static_cast<uint32_t>(*v);
  }
  caster_options.reuse = !args->has("--no-reuse");
  const bool regular = args->has("--regular");
  const bool quiet = args->has("--quiet");

  auto source = open_source(input, args->value("--phantom-size"), regular);
  if (!source.ok()) return fail(kName, source.status());
  const VolumeInfo& info = (*source)->info();
  auto range = parse_step_span(*args, (*source)->step_count());
  if (!range.ok()) return step_span_error(kName, range.status());

  // The TF: a file, or a preset over the value range of the first step rendered; by default
  // "auto", a window on that step's 1st-99th percentiles (the vessels preset left real MRI black).
  if (auto tf = resolve_tf(args->value("--tf").value_or("auto"), **source, range->first); tf.ok()) {
    settings.tf = *tf;
  } else {
    return tf.status().code() == ErrorCode::kNotFound ? usage_error(kName, tf.status().message()) : fail(kName, tf.status());
  }
  if (args->has("--print-tf")) std::printf("%s", render::to_json(settings.tf).c_str());

  std::unique_ptr<render::Renderer> renderer;
  if (auto name = args->value("--renderer"); name && *name != "raycast") {
    auto r = named_renderer(*name);
    if (!r.ok()) return fail(kName, r.status());
    renderer = std::move(*r);
  } else {
    renderer = std::make_unique<render::RayCaster>(caster_options);
  }

  if (args->has("--out") && args->has("--output")) return usage_error(kName, "--out and -o / --output are one option");
  const auto out = args->has("--out") ? args->value("--out") : args->value("--output");
  const auto sheet_path = args->value("--contact-sheet");
  if (Status s = refuse_existing_images(*args, out, sheet_path, *range); !s.ok()) return fail(kName, s);
  std::vector<ImageRgba8> sheet;
  ProgressBar bar("render", !quiet);
  double total_render_ms = 0, first_render_ms = 0, total_decode_ms = 0;
  uint64_t pixels_cast = 0, samples = 0, shaded = 0;
  // The first step's share on its own: it renders afresh, and an average over all steps would
  // hide what a later step costs.
  uint64_t first_pixels_cast = 0, first_samples = 0;
  // The baseline: every step decoded to a dense volume and ray cast whole, from scratch.
  render::RegularRayCaster regular_caster;
  uint32_t done = 0;
  // Cycle times: from the start of playback (or the previous step's end) to each step's image,
  // decoding and reading included: the thesis's cycle time.
  auto cycle_start = std::chrono::steady_clock::now();
  double first_cycle_ms = 0, total_cycle_ms = 0;
  auto sink = [&](const render::BrickFrame& frame, const ImageRgbaF& image, const render::PlaybackTiming& timing) -> Status {
    const double cycle_ms = ms_since(cycle_start);
    total_cycle_ms += cycle_ms;
    if (done == 0) first_cycle_ms = cycle_ms;
    if (done == 0) first_render_ms = timing.render_ms;
    total_render_ms += timing.render_ms;
    total_decode_ms += timing.decode_ms;
    if (regular) {
      samples += regular_caster.last_stats().samples;
      shaded += regular_caster.last_stats().shaded_samples;
    } else if (auto* caster = dynamic_cast<render::RayCaster*>(renderer.get())) {
      pixels_cast += caster->last_stats().pixels_rendered;
      samples += caster->last_stats().samples;
      shaded += caster->last_stats().shaded_samples;
    }
    if (done == 0) first_pixels_cast = pixels_cast, first_samples = samples;
    if (out) {
      V4D_ASSIGN_OR_RETURN(auto path, frame_path(*out, frame.step, range->count));
      if (done == 0 && path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
      V4D_RETURN_IF_ERROR(write_image(image, path));
    }
    if (sheet_path) sheet.push_back(to_rgba8(image));
    ++done;
    bar.update(done, range->count);
    if (args->has("--verbose")) {
      std::fprintf(stderr, "%s: step %u: decode wait %.1f ms, render %.1f ms\n", kName, frame.step, timing.decode_ms,
                   timing.render_ms);
    }
    cycle_start = std::chrono::steady_clock::now();  // writing the image is not part of a cycle
    return Status();
  };

  uint64_t repeat = 1;
  if (auto r = args->value("--repeat")) {
    auto v = parse_uint(*r, "--repeat");
    if (!v.ok() || *v < 1 || *v > 10000) return usage_error(kName, "--repeat takes 1..10000");
    repeat = *v;
  }
  if (repeat > 1) {
    // Frame-rate timing, as VTK's benchmarks do: one step rendered again and again with the
    // camera nudged by ±0.01° so nothing image-space is reused; the volume's min–max grid and
    // gradients are built by the first frame and kept.
    if (range->count != 1) return usage_error(kName, "--repeat needs one step (--time T)");
    if (auto s = (*source)->seek(range->first); !s.ok()) return fail(kName, s);
    auto frame = (*source)->next();
    if (!frame.ok()) return fail(kName, frame.status());
    render::RayCaster caster(regular ? render::regular_ray_caster_options() : caster_options);
    const double azimuth = settings.camera.azimuth;
    std::vector<double> times;
    ImageRgbaF last;
    // Frames after the first say that nothing changed, so that the caster keeps what it built.
    render::BrickFrame unchanged = **frame;
    unchanged.all_changed = false;
    unchanged.changed.clear();
    for (uint64_t i = 0; i < repeat; ++i) {
      settings.camera.azimuth = azimuth + (i % 2 ? 0.01 : -0.01);
      const auto start = std::chrono::steady_clock::now();
      auto image = caster.render(i == 0 ? **frame : unchanged, settings);
      times.push_back(ms_since(start));
      if (!image.ok()) return fail(kName, image.status());
      last = std::move(*image);
    }
    if (out) {
      auto path = frame_path(*out, (*frame)->step, 1);
      if (!path.ok()) return usage_error(kName, path.status().message());
      if (auto s = write_image(last, *path); !s.ok()) return fail(kName, s);
    }
    std::vector<double> later(times.begin() + 1, times.end());
    std::sort(later.begin(), later.end());
    std::fprintf(stderr, "%s: step %u %ux%u, %s, %llu frames: first %.1f ms, then median %.1f ms, min %.1f ms, %.2f M samples/frame\n",
                 kName, (*frame)->step, settings.camera.width, settings.camera.height, regular ? "regular ray-caster" : "raycast",
                 static_cast<unsigned long long>(repeat), times[0], later[later.size() / 2], later[0],
                 caster.last_stats().samples / 1e6);
    return kExitOk;
  }

  Status status;
  cycle_start = std::chrono::steady_clock::now();
  if (auto second_input = args->value("--fuse")) {
    // Fusion: step t of IN with step t of the second sequence, whole rays.
    auto second = open_source(*second_input, args->value("--phantom-size"));
    if (!second.ok()) return fail(kName, second.status());
    if ((*second)->info().dims != info.dims) {
      return fail(kName, Status(ErrorCode::kInvalidArgument, "--fuse: " + *second_input + " is " + to_string((*second)->info().dims) +
                                                                 ", not " + to_string(info.dims) + ": fusion needs registered volumes"));
    }
    render::Fusion fusion;
    if (auto tf = resolve_tf(args->value("--fuse-tf").value_or("grey"), **second, range->first); tf.ok()) {
      fusion.second_tf = *tf;
    } else {
      return tf.status().code() == ErrorCode::kNotFound ? usage_error(kName, tf.status().message()) : fail(kName, tf.status());
    }
    if (auto w = args->value("--fuse-weights")) {
      const auto comma = w->find(',');
      auto w1 = parse_double(w->substr(0, comma), "--fuse-weights");
      auto w2 = comma == std::string::npos ? w1 : parse_double(w->substr(comma + 1), "--fuse-weights");
      if (!w1.ok() || !w2.ok() || comma == std::string::npos) return usage_error(kName, "--fuse-weights takes W1,W2 in [0, 1]");
      fusion.first_weight = {{0, *w1}};
      fusion.second_weight = {{0, *w2}};
    }
    status = (*source)->seek(range->first);
    if (status.ok()) status = (*second)->seek(range->first);
    for (uint32_t i = 0; status.ok() && i < range->count; ++i) {
      auto start = std::chrono::steady_clock::now();
      auto a = (*source)->next();
      if (!a.ok()) {
        status = a.status();
        break;
      }
      auto b = (*second)->next();
      if (!b.ok()) {
        status = b.status();
        break;
      }
      render::PlaybackTiming timing;
      timing.decode_ms = ms_since(start);
      start = std::chrono::steady_clock::now();
      auto image = render::render_fused(*(*a)->volume, *(*b)->volume, info, settings, fusion);
      timing.render_ms = ms_since(start);
      status = image.ok() ? sink(**a, *image, timing) : image.status();
    }
  } else {
    // The regular ray-caster is played as reuse is: the next step read (or decoded) beside this
    // one's render.
    render::Renderer& played = regular ? static_cast<render::Renderer&>(regular_caster) : *renderer;
    status = render::play(**source, played, settings, range->first, range->count, sink);
  }
  if (!status.ok()) return fail(kName, status);
  if (sheet_path) {
    const uint32_t columns = static_cast<uint32_t>(std::ceil(std::sqrt(double(sheet.size()))));
    if (auto s = write_png(contact_sheet(sheet, columns), *sheet_path); !s.ok()) return fail(kName, s);
  }
  if (!quiet) {
    const double pixels = double(settings.camera.width) * settings.camera.height * done;
    std::fprintf(stderr, "%s: %u step(s) %ux%u, %s, render %.1f ms/step (first %.1f ms, later %.1f ms), decode wait %.1f ms/step",
                 kName, done, settings.camera.width, settings.camera.height,
                 regular ? "regular ray-caster" : std::string(renderer->name()).c_str(), total_render_ms / done, first_render_ms,
                 done > 1 ? (total_render_ms - first_render_ms) / (done - 1) : 0.0, total_decode_ms / done);
    std::fprintf(stderr, ", cycle %.1f ms/step (first %.1f ms, later %.1f ms)", total_cycle_ms / done, first_cycle_ms,
                 done > 1 ? (total_cycle_ms - first_cycle_ms) / (done - 1) : 0.0);
    const double step_pixels = double(settings.camera.width) * settings.camera.height;
    if (!regular && pixels_cast > 0) {
      std::fprintf(stderr, ", %.0f%% of pixels re-cast", 100.0 * pixels_cast / pixels);
      if (done > 1) std::fprintf(stderr, " (later %.0f%%)", 100.0 * (pixels_cast - first_pixels_cast) / (step_pixels * (done - 1)));
    }
    if (samples > 0) {
      std::fprintf(stderr, ", %.2f M samples/step", samples / 1e6 / done);
      if (done > 1) std::fprintf(stderr, " (first %.2f M, later %.2f M)", first_samples / 1e6, (samples - first_samples) / 1e6 / (done - 1));
      std::fprintf(stderr, ", %.2f M shaded/step", shaded / 1e6 / done);
    }
    std::fprintf(stderr, "\n");
  }
  return kExitOk;
}

}  // namespace v4d::cli
