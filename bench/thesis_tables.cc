// The thesis's per-dataset tables, for our data, measured in one run on this machine:
//  - Rendering (its chapter 4 and 5 tables): per dataset and image size, the cycle time — read,
//    decode and render one step — of the regular ray-caster on uncompressed NIfTI against MVD- and
//    DLLO-based playback with partial-image reuse (16³ render blocks, the next step decoded while
//    the current one renders); Speedup = regular / reuse, Speedup* the same without the first
//    step; E_A / E_T of every reuse image against the regular image of its step (the largest over
//    the steps) beside the inter-step E_A / E_T of the regular images, the thesis's yardstick.
//  - Table 4.9: blocks to process with global coherence (every KeyBlock decoded once, wherever and
//    whenever it is used) against temporal coherence alone (a block processed again whenever its
//    voxels differ from the same block of the previous step), from the MVD file; DLLO's leaf
//    octants and changed octants beside them.
//  - I/O per step: bytes read to play each step (its record, and the first step of a GOV its
//    GOV's header), MVD vs DLLO vs raw, as a table and a PNG plot (one panel per dataset).
// Every dataset is encoded in both formats at each setting: a max-abs error of a share of its
// value range (default 1 %) and the thesis's NED threshold (default 0.1, what its rendering
// tables used; NED lets noise be absorbed where max-abs cannot); the view is spec/rendering.md's
// default (azimuth 30°, elevation 20°, orthographic), the transfer function the `vessels` preset
// over the first step's value range (`v4d render --tf vessels`), 2 threads. Compare ratios
// between rows of one run only.
//
// usage: v4d_thesis_tables [--images WxH,...] [--share F] [--ned D] [--plot FILE.png] [--json FILE]
//                          (--dataset KIND:X,Y,Z,T | FILE.nii[.gz]) ...
//   --images   image sizes (default 500x500,512x512: the thesis's and ours)
//   --share    max-abs error as a share of the value range (default 0.01; 0 = no max-abs files)
//   --ned      NED threshold (default 0.1; 0 = no NED files)
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <vector>

#include "dllo/encoder.h"
#include "dllo/reader.h"
#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "plot/line_plot.h"
#include "render/brick_source.h"
#include "render/playback.h"
#include "render/ray_caster.h"
#include "render/transfer_function.h"
#include "v4d/atomic_file.h"
#include "v4d/image.h"
#include "v4d/image_io.h"
#include "v4d/metrics.h"
#include "v4d/nifti_io.h"
#include "v4d/phantom.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

[[noreturn]] void die(const v4d::Status& s) {
  std::fprintf(stderr, "v4d_thesis_tables: %s\n", s.to_string().c_str());
  std::exit(1);
}
template <class T>
T must(v4d::Result<T> r) {
  if (!r.ok()) die(r.status());
  return std::move(r).value();
}
void must(const v4d::Status& s) {
  if (!s.ok()) die(s);
}

// One error setting's two files.
struct Encoding {
  std::string setting;  // "max-abs 40", "NED 0.1"
  fs::path mvd, dllo;
};

// One dataset's files: the voxels as uncompressed NIfTI (what the regular ray-caster reads) and
// the encodings.
struct Dataset {
  std::string name;
  v4d::VolumeInfo info;
  uint32_t steps = 0;
  double lo = 0, hi = 0;
  fs::path nifti;
  std::vector<Encoding> encodings;
};

// Mean of v[from..]; NaN when that is empty.
double mean_from(const std::vector<double>& v, size_t from) {
  if (v.size() <= from) return NAN;
  return std::accumulate(v.begin() + static_cast<ptrdiff_t>(from), v.end(), 0.0) /
         static_cast<double>(v.size() - from);
}

// Per step: its cycle time and image.
struct Playback {
  std::vector<double> cycle_ms;
  std::vector<v4d::ImageRgba8> images;
  double mean(size_t from = 0) const { return mean_from(cycle_ms, from); }
};

// The regular ray-caster on the NIfTI steps, played as reuse is (the next step read beside this
// one's render), the steps not compared (it draws each afresh).
Playback play_regular(const Dataset& d, const render::RenderSettings& settings) {
  Playback p;
  auto source = render::dense_brick_source(must(v4d::open_nifti(d.nifti)), /*compare_steps=*/false);
  render::RegularRayCaster regular;
  auto cycle_start = Clock::now();
  must(render::play(*source, regular, settings, 0, d.steps,
                    [&](const render::BrickFrame&, const v4d::ImageRgbaF& image, const render::PlaybackTiming&) {
                      p.cycle_ms.push_back(ms_since(cycle_start));
                      p.images.push_back(v4d::to_rgba8(image));
                      cycle_start = Clock::now();  // keeping the image is not part of a cycle
                      return v4d::Status();
                    }));
  return p;
}

Playback play_with_reuse(const fs::path& path, const render::RenderSettings& settings) {
  Playback p;
  auto source = must(render::open_brick_source(path));
  render::RayCasterOptions options;
  options.block_edge = 16;
  render::RayCaster caster(options);
  auto cycle_start = Clock::now();
  must(render::play(
      *source, caster, settings, 0, source->step_count(),
      [&](const render::BrickFrame&, const v4d::ImageRgbaF& image, const render::PlaybackTiming&) {
        p.cycle_ms.push_back(ms_since(cycle_start));
        p.images.push_back(v4d::to_rgba8(image));
        cycle_start = Clock::now();  // keeping the image is not part of a cycle
        return v4d::Status();
      }));
  return p;
}

struct ImageErrors {
  double e_a = 0, e_t = 0;
};

// Largest E_A and E_T of `test` against `ref` over the steps.
ImageErrors max_errors(const Playback& ref, const Playback& test) {
  ImageErrors worst;
  for (size_t t = 0; t < ref.images.size(); ++t) {
    auto e = must(v4d::image_error(ref.images[t], test.images[t]));
    worst.e_a = std::max(worst.e_a, e.e_a);
    worst.e_t = std::max(worst.e_t, e.e_t);
  }
  return worst;
}

// Mean E_A and E_T between successive regular images.
ImageErrors inter_step_errors(const Playback& regular) {
  ImageErrors mean;
  const size_t pairs = regular.images.size() - 1;
  for (size_t t = 1; t <= pairs; ++t) {
    auto e = must(v4d::image_error(regular.images[t - 1], regular.images[t]));
    mean.e_a += e.e_a / static_cast<double>(pairs);
    mean.e_t += e.e_t / static_cast<double>(pairs);
  }
  return pairs ? mean : ImageErrors{NAN, NAN};
}

std::string fmt(const char* format, double a, double b = 0) {
  char text[96];
  std::snprintf(text, sizeof text, format, a, b);
  return text;
}

Json rendering_rows(const Dataset& d, uint32_t width, uint32_t height) {
  Json rows = Json::array();
  render::RenderSettings settings;
  settings.camera.width = width;
  settings.camera.height = height;
  settings.tf = must(render::preset_transfer_function("vessels", d.lo, d.hi));
  const Playback regular = play_regular(d, settings);
  const ImageErrors inter = inter_step_errors(regular);
  for (const Encoding& encoding : d.encodings) {
    for (auto [format, path] : {std::pair{"MVD", encoding.mvd}, std::pair{"DLLO", encoding.dllo}}) {
      const Playback reuse = play_with_reuse(path, settings);
      const ImageErrors e = max_errors(regular, reuse);
      const double speedup = regular.mean() / reuse.mean(),
                   speedup_star = regular.mean(1) / reuse.mean(1);
      std::printf("| %s | %ux%u | %s %s | %s / %s | %s / %s | %.2f | %s | %s | %s |\n",
                  d.name.c_str(), width, height, format, encoding.setting.c_str(),
                  fmt("%.1f", regular.cycle_ms[0]).c_str(), fmt("%.1f", regular.mean(1)).c_str(),
                  fmt("%.1f", reuse.cycle_ms[0]).c_str(), fmt("%.1f", reuse.mean(1)).c_str(),
                  speedup, std::isfinite(speedup_star) ? fmt("%.2f", speedup_star).c_str() : "",
                  fmt("%.1f / %.2f", e.e_a, e.e_t).c_str(),
                  fmt("%.1f / %.2f", inter.e_a, inter.e_t).c_str());
      rows.push_back({{"dataset", d.name},
                      {"width", width},
                      {"height", height},
                      {"format", format},
                      {"setting", encoding.setting},
                      {"regular_cycle_ms", regular.cycle_ms},
                      {"reuse_cycle_ms", reuse.cycle_ms},
                      {"speedup", speedup},
                      {"speedup_star", std::isfinite(speedup_star) ? Json(speedup_star) : Json()},
                      {"e_a_max", e.e_a},
                      {"e_t_max", e.e_t},
                      {"inter_step_e_a", std::isfinite(inter.e_a) ? Json(inter.e_a) : Json()},
                      {"inter_step_e_t", std::isfinite(inter.e_t) ? Json(inter.e_t) : Json()}});
    }
  }
  return rows;
}

// Whether the voxels of the box at `origin` of `shape` differ between a and b.
bool block_differs(const v4d::Volume& a, const v4d::Volume& b, v4d::Dims origin, v4d::Dims shape) {
  const size_t voxel = v4d::voxel_size(a.type());
  const v4d::Dims dims = a.dims();
  auto pa = a.bytes(), pb = b.bytes();
  for (uint32_t z = origin.z; z < origin.z + shape.z; ++z) {
    for (uint32_t y = origin.y; y < origin.y + shape.y; ++y) {
      const size_t at = ((size_t{z} * dims.y + y) * dims.x + origin.x) * voxel;
      if (std::memcmp(pa.data() + at, pb.data() + at, size_t{shape.x} * voxel) != 0) return true;
    }
  }
  return false;
}

struct StreamStats {
  // Table 4.9.
  uint64_t block_grid = 0, block_uses = 0, temporal = 0, global = 0;
  uint64_t leaves = 0, changed_octants = 0;
  // Bytes read per step.
  std::vector<double> mvd_bytes, dllo_bytes;
};

// Adds each GOV's bytes outside its step records (its header) to its first step.
template <class Govs>
void add_gov_overhead(const Govs& govs, std::vector<double>& bytes) {
  for (const auto& g : govs) {
    double records = 0;
    for (uint32_t t = g.first_step; t < g.first_step + g.step_count && t < bytes.size(); ++t)
      records += bytes[t];
    if (g.first_step < bytes.size()) bytes[g.first_step] += static_cast<double>(g.size) - records;
  }
}

StreamStats stream_stats(const Dataset& d, const Encoding& e) {
  StreamStats s;
  auto mvd = must(mvd::Reader::open(e.mvd));
  s.block_grid = mvd->block_count();
  v4d::Volume previous, current;
  for (uint32_t t = 0; t < d.steps; ++t) {
    const mvd::StepFrame* frame = must(mvd->next());
    must(mvd->reconstruct(current));
    for (uint64_t location = 0; location < frame->table.size(); ++location) {
      if (frame->table[location] == mvd::kEmptyBlock) continue;
      ++s.block_uses;
      if (t == 0 ||
          block_differs(previous, current, mvd->block_origin(location), mvd->block_shape(location)))
        ++s.temporal;
    }
    s.global += frame->new_homogeneous + frame->new_voxels;
    s.mvd_bytes.push_back(static_cast<double>(frame->record_size));
    std::swap(previous, current);
  }
  add_gov_overhead(mvd->info().govs, s.mvd_bytes);
  auto dllo = must(dllo::Reader::open(e.dllo));
  for (uint32_t t = 0; t < d.steps; ++t) {
    const dllo::StepFrame* frame = must(dllo->next());
    s.leaves += dllo->leaves().size();
    s.changed_octants += frame->changed.size();
    s.dllo_bytes.push_back(static_cast<double>(frame->record_bytes));
  }
  add_gov_overhead(dllo->info().govs, s.dllo_bytes);
  return s;
}

Dataset prepare(std::unique_ptr<v4d::VolumeSequence> input, std::string name, double share,
                double ned, const fs::path& work) {
  Dataset d;
  d.name = std::move(name);
  auto sequence = must(v4d::read_all(*input));
  d.info = sequence->info();
  d.steps = sequence->step_count();
  v4d::ErrorAccumulator first;
  must(first.add(sequence->step(0), sequence->step(0)));
  d.lo = first.stats().ref_min, d.hi = first.stats().ref_max;
  v4d::ErrorAccumulator all;
  for (uint32_t t = 0; t < d.steps; ++t) must(all.add(sequence->step(t), sequence->step(t)));
  std::string stem = d.name;
  std::replace_if(
      stem.begin(), stem.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); },
      '-');
  d.nifti = work / (stem + ".nii");
  must(v4d::write_nifti(*sequence, d.nifti));
  std::vector<std::pair<v4d::ErrorMode, double>> settings;
  if (share > 0) {
    const double range = all.stats().ref_max - all.stats().ref_min;
    settings.push_back({v4d::ErrorMode::kMaxAbs, std::max(1.0, std::floor(share * range))});
  }
  if (ned > 0) settings.push_back({v4d::ErrorMode::kNed, ned});
  for (auto [mode, bound] : settings) {
    Encoding e;
    e.setting = mode == v4d::ErrorMode::kNed ? fmt("NED %g", bound) : fmt("max-abs %g", bound);
    const std::string tag = stem + (mode == v4d::ErrorMode::kNed ? "-ned" : "-maxabs");
    e.mvd = work / (tag + ".mvd"), e.dllo = work / (tag + ".dllo");
    mvd::EncoderOptions m;
    m.mode = mode;
    m.error_bound = bound;
    must(mvd::encode(*sequence, e.mvd, m));
    dllo::EncoderOptions o;
    o.mode = mode;
    o.error_bound = bound;
    must(dllo::encode(*sequence, e.dllo, o));
    d.encodings.push_back(std::move(e));
  }
  return d;
}

std::string size_text(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB"};
  int u = 0;
  while (bytes >= 1000 && u < 3) bytes /= 1000, ++u;
  return fmt(u ? "%.1f " : "%.0f ", bytes) + units[u];
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::pair<uint32_t, uint32_t>> images = {{500, 500}, {512, 512}};
  double share = 0.01, ned = 0.1;
  std::string plot_path, json_path;
  std::vector<std::string> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--images" && i + 1 < argc) {
      images.clear();
      std::string list = argv[++i];
      for (size_t at = 0; at < list.size();) {
        unsigned w, h;
        if (std::sscanf(list.c_str() + at, "%ux%u", &w, &h) != 2 || w == 0 || h == 0) {
          std::fprintf(stderr, "v4d_thesis_tables: --images takes WxH[,WxH...]\n");
          return 2;
        }
        images.push_back({w, h});
        const size_t comma = list.find(',', at);
        at = comma == std::string::npos ? list.size() : comma + 1;
      }
    } else if (a == "--share" && i + 1 < argc) {
      share = std::atof(argv[++i]);
    } else if (a == "--ned" && i + 1 < argc) {
      ned = std::atof(argv[++i]);
    } else if (a == "--plot" && i + 1 < argc) {
      plot_path = argv[++i];
    } else if (a == "--json" && i + 1 < argc) {
      json_path = argv[++i];
    } else if (a == "--dataset" && i + 1 < argc) {
      inputs.push_back(std::string("phantom:") + argv[++i]);
    } else if (a.starts_with("--")) {
      std::fprintf(stderr, "v4d_thesis_tables: unknown option %s\n", a.c_str());
      return 2;
    } else {
      inputs.push_back(a);
    }
  }
  if (inputs.empty() || (share <= 0 && ned <= 0)) {
    std::fprintf(stderr,
                 "usage: v4d_thesis_tables [--images WxH,...] [--share F] [--ned D] [--plot "
                 "FILE.png] [--json FILE] "
                 "(--dataset KIND:X,Y,Z,T | FILE.nii[.gz]) ...\n");
    return 2;
  }
  const fs::path work =
      fs::temp_directory_path() / ("v4d-thesis-tables-" + std::to_string(getpid()));
  fs::create_directories(work);

  std::vector<Dataset> datasets;
  for (const auto& input : inputs) {
    char kind[16];
    unsigned x, y, z, t;
    if (std::sscanf(input.c_str(), "phantom:%15[a-z]:%u,%u,%u,%u", kind, &x, &y, &z, &t) == 5) {
      v4d::PhantomOptions o;
      o.kind = must(v4d::parse_phantom_kind(kind));
      o.dims = {x, y, z};
      o.steps = t;
      char name[80];
      std::snprintf(name, sizeof name, "%s %u×%u×%u×%u", kind, x, y, z, t);
      datasets.push_back(prepare(must(v4d::make_phantom(o)), name, share, ned, work));
    } else if (input.starts_with("phantom:")) {
      std::fprintf(stderr, "v4d_thesis_tables: --dataset takes KIND:X,Y,Z,T\n");
      return 2;
    } else {
      datasets.push_back(prepare(must(v4d::open_nifti(input)), fs::path(input).filename().string(),
                                 share, ned, work));
    }
  }

  Json result = {{"share", share},
                 {"rendering", Json::array()},
                 {"coherence", Json::array()},
                 {"io", Json::array()}};
  std::printf(
      "## Rendering: the regular ray-caster against MVD and DLLO playback with reuse (the thesis's "
      "tables)\n\n");
  std::printf(
      "Cycle = read + decode + render of one step, ms; the regular ray-caster reads uncompressed "
      "NIfTI and\n"
      "renders every step whole. Files at max-abs %.3g %% of each dataset's value range and at NED "
      "%g; fixed view\n"
      "(azimuth 30°, elevation 20°, orthographic), TF preset `vessels`, shading, 2 threads, 16³ "
      "render blocks.\n\n",
      share * 100, ned);
  std::printf(
      "| dataset | image | format | regular cycle ms (first / later) | reuse cycle ms (first / "
      "later) | Speedup | "
      "Speedup* | E_A / E_T vs regular (max) | inter-step E_A / E_T (mean) |\n");
  std::printf("| --- | --- | --- | --- | --- | ---: | ---: | --- | --- |\n");
  for (const auto& d : datasets) {
    for (auto [w, h] : images) {
      for (auto& row : rendering_rows(d, w, h)) result["rendering"].push_back(row);
      std::fflush(stdout);
    }
  }

  std::printf(
      "\n## Blocks to process: global against temporal coherence (the thesis's table 4.9)\n\n");
  std::printf(
      "MVD (32×32×16 blocks). Temporal coherence: a block is decoded and rendered at its first "
      "step and again\n"
      "whenever its voxels differ from the same block of the previous step. Global coherence: "
      "every KeyBlock\n"
      "is decoded once, wherever and whenever it is used. DLLO: leaf octants summed over the steps "
      "against\n"
      "the octants its dLLOs replace or remove.\n\n");
  std::printf(
      "| dataset | setting | blocks per step | non-empty block uses | temporal coherence | global "
      "coherence (KeyBlocks) | "
      "global / temporal | DLLO leaves | DLLO changed octants |\n");
  std::printf("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  std::vector<v4d::ImageRgba8> panels;
  std::vector<std::string> io_rows;
  const std::array<std::array<uint8_t, 3>, 4> colours = {
      {{200, 40, 40}, {40, 80, 200}, {230, 140, 20}, {20, 160, 160}}};
  for (const auto& d : datasets) {
    const double raw = static_cast<double>(d.info.volume_bytes());
    bench::LinePlot plot;
    plot.title = d.name + ": bytes read per step";
    plot.y_label = "bytes";
    plot.series = {{"raw", {128, 128, 128}, std::vector<double>(d.steps, raw)}};
    for (const Encoding& e : d.encodings) {
      const StreamStats s = stream_stats(d, e);
      std::printf(
          "| %s | %s | %llu | %llu | %llu | %llu | %.3f | %llu | %llu |\n", d.name.c_str(),
          e.setting.c_str(), static_cast<unsigned long long>(s.block_grid),
          static_cast<unsigned long long>(s.block_uses),
          static_cast<unsigned long long>(s.temporal), static_cast<unsigned long long>(s.global),
          s.temporal ? static_cast<double>(s.global) / static_cast<double>(s.temporal) : NAN,
          static_cast<unsigned long long>(s.leaves),
          static_cast<unsigned long long>(s.changed_octants));
      result["coherence"].push_back({{"dataset", d.name},
                                     {"setting", e.setting},
                                     {"blocks_per_step", s.block_grid},
                                     {"block_uses", s.block_uses},
                                     {"temporal", s.temporal},
                                     {"global", s.global},
                                     {"dllo_leaves", s.leaves},
                                     {"dllo_changed_octants", s.changed_octants}});
      auto first_later = [&](const std::vector<double>& v) {
        return size_text(v[0]) + (v.size() > 1 ? " / " + size_text(mean_from(v, 1)) : "");
      };
      io_rows.push_back("| " + d.name + " | " + e.setting + " | " + size_text(raw) + " | " +
                        first_later(s.mvd_bytes) + " | " + first_later(s.dllo_bytes) + " |");
      result["io"].push_back({{"dataset", d.name},
                              {"setting", e.setting},
                              {"raw_bytes_per_step", raw},
                              {"mvd_bytes", s.mvd_bytes},
                              {"dllo_bytes", s.dllo_bytes}});
      const size_t c = plot.series.size() - 1;
      plot.series.push_back({"MVD " + e.setting, colours[c % colours.size()], s.mvd_bytes});
      plot.series.push_back({"DLLO " + e.setting, colours[(c + 1) % colours.size()], s.dllo_bytes});
    }
    panels.push_back(bench::draw_line_plot(plot));
  }
  std::printf("\n## I/O per step: bytes read to play each step (the thesis's I/O figures)\n\n");
  std::printf(
      "A step's record, and at the first step of a GOV its GOV header; the file header is read "
      "once at open.\n\n");
  std::printf(
      "| dataset | setting | raw per step | MVD (first / later mean) | DLLO (first / later mean) "
      "|\n");
  std::printf("| --- | --- | ---: | ---: | ---: |\n");
  for (const auto& row : io_rows) std::printf("%s\n", row.c_str());
  if (!plot_path.empty()) {
    must(v4d::write_png(
        v4d::contact_sheet(panels, panels.size() > 1 ? 2 : 1, 8, {255, 255, 255, 255}), plot_path));
    std::printf("\nPlot: `%s` (log scale, one panel per dataset).\n",
                fs::path(plot_path).filename().c_str());
  }
  if (!json_path.empty()) {
    const std::string text = result.dump(1) + "\n";
    must(v4d::write_file_atomically(json_path,
                                    {reinterpret_cast<const uint8_t*>(text.data()), text.size()}));
  }
  fs::remove_all(work);
  return 0;
}
