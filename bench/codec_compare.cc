// Side-by-side compression table: MVD and DLLO against what users would pick instead — zlib -6 (the
// content of a .nii.gz), zstd -3 and -19 (on both cores, as MVD and DLLO), ZFP (reversible, and fixed-accuracy at the same max-abs
// bound as MVD; per 3D volume and as one 4D array) — on the built-in phantoms and, when given,
// real NIfTI files. Every codec runs on the same voxels in the same process; times are wall
// clock on this machine, so read the ratios between rows, not the absolute figures. Each time is
// the fastest of repeated runs (at least 3, and until 0.3 s were spent; once for a run of a second
// or more): a single run of a small file takes a millisecond or two, where scheduling noise and
// first-touch page faults would decide the ratio.
//
// Lossy rows at max-abs 0.5 %, 1 % and 2 % of the value range (ZFP tuned to each bound, MVD, DLLO)
// and at NED 0.1; containers also report the time to open, seek to the middle step and decode it.
//
// Decoder peak RSS: each row's encoded stream is written to a temporary file and decoded by a
// fresh child process (this program again, with --decoder-rss), which reads it in chunks and
// delivers one step at a time, as a viewer streaming the series would; its peak resident set
// (VmHWM of its own address space, which the child reports: wait4's ru_maxrss would carry the
// parent's peak across the spawn) is the figure. ZFP 4D can only deliver the whole 4D array at once. The
// footnote gives the peak of a child that decodes nothing (the program and its libraries).
//
// usage: v4d_codec_compare [--size X,Y,Z,T | --dataset KIND:X,Y,Z,T ...] [--no-phantoms] [--json FILE]
//                          [FILE.nii[.gz] ...]
//   --size     the three phantoms at one size (default 160,160,48,8)
//   --dataset  one phantom (vessels, heart, abdomen) at its own size, instead; repeatable
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zfp.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dllo/encoder.h"
#include "dllo/reader.h"
#include "mvd/encoder.h"
#include "mvd/reader.h"
#include "v4d/atomic_file.h"
#include "v4d/byte_source.h"
#include "v4d/deflate.h"
#include "v4d/metrics.h"
#include "v4d/nifti_io.h"
#include "v4d/phantom.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Fastest wall time of `body` over at least 3 runs and until 0.3 s were spent (at most 200 runs);
// a run of a second or more is timed once (the thesis-sized datasets: zstd -19 of 356 MB).
double best_seconds(const std::function<void()>& body) {
  double best = INFINITY, spent = 0;
  for (int run = 0; run < 200 && (spent < 0.3 || (run < 3 && best < 1.0)); ++run) {
    const auto t0 = Clock::now();
    body();
    const double s = seconds_since(t0);
    best = std::min(best, s);
    spent += s;
  }
  return best;
}

struct Row {
  std::string codec;
  size_t bytes = 0;
  double max_abs = 0, psnr = INFINITY, encode_s = 0, decode_s = 0;
  double seek_s = NAN;  // containers: open, seek to the middle step, decode it
  double rss_mib = NAN;  // peak resident set of a child process decoding the stream
};

struct Dataset {
  std::string name;
  std::unique_ptr<v4d::InMemorySequence> seq;
  std::vector<uint8_t> raw;  // all steps, concatenated
  double range = 0;
};

v4d::ErrorStats error_of(const Dataset& d, const std::vector<v4d::Volume>& decoded) {
  v4d::ErrorAccumulator acc;
  for (uint32_t t = 0; t < d.seq->step_count(); ++t) (void)acc.add(d.seq->step(t), decoded[t]);
  return acc.stats();
}

// ---- Decoder peak RSS, measured in a child process ----

extern "C" char** environ;

// Which decoder the child runs: the stream's codec, plus what ZFP needs to rebuild its fields.
struct DecoderJob {
  std::string codec;  // none, zlib, zstd, zfp3d, zfp4d, mvd, dllo
  v4d::Dims dims;
  uint32_t steps = 0;
  uint64_t volume_bytes = 0;
  double tolerance = -1;  // ZFP: < 0 reversible
};

// Child side. The stream is read in 1 MiB chunks (MVD and DLLO read what their reader asks
// for) and decoded into one step's buffer, reused for every step.
int decode_for_rss(const DecoderJob& job, const std::string& path) {
  if (job.codec == "none") return 0;
  auto stream_steps = [&](auto opened) {
    if (!opened.ok()) return 1;
    v4d::Volume volume;
    for (uint32_t t = 0; t < job.steps; ++t) {
      if (!(*opened)->next().ok() || !(*opened)->reconstruct(volume).ok()) return 1;
    }
    return 0;
  };
  if (job.codec == "mvd") return stream_steps(mvd::Reader::open(path));
  if (job.codec == "dllo") return stream_steps(dllo::Reader::open(path));
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> chunk(1 << 20), step(job.volume_bytes);
  auto read_chunk = [&] {
    in.read(reinterpret_cast<char*>(chunk.data()), static_cast<std::streamsize>(chunk.size()));
    return static_cast<size_t>(in.gcount());
  };
  if (job.codec == "zlib") {
    z_stream z{};
    if (inflateInit(&z) != Z_OK) return 1;
    int rc = Z_OK;
    while (rc != Z_STREAM_END) {
      if (z.avail_in == 0) {
        z.next_in = chunk.data();
        z.avail_in = static_cast<uInt>(read_chunk());
        if (z.avail_in == 0) break;
      }
      if (z.avail_out == 0) z.next_out = step.data(), z.avail_out = static_cast<uInt>(step.size());
      rc = inflate(&z, Z_NO_FLUSH);
      if (rc != Z_OK && rc != Z_STREAM_END) break;
    }
    inflateEnd(&z);
    return rc == Z_STREAM_END ? 0 : 1;
  }
  if (job.codec == "zstd") {
    ZSTD_DStream* z = ZSTD_createDStream();
    ZSTD_outBuffer out{step.data(), step.size(), 0};
    size_t rc = 1;
    for (size_t n; rc != 0 && (n = read_chunk()) > 0;) {
      ZSTD_inBuffer zin{chunk.data(), n, 0};
      while (zin.pos < zin.size && rc != 0) {
        if (out.pos == out.size) out.pos = 0;
        rc = ZSTD_decompressStream(z, &out, &zin);
        if (ZSTD_isError(rc)) return 1;
      }
    }
    ZSTD_freeDStream(z);
    return rc == 0 ? 0 : 1;
  }
  if (job.codec == "zfp3d" || job.codec == "zfp4d") {
    // Fields prefixed by their size (u64): one per step, or one 4D array.
    const bool as_4d = job.codec == "zfp4d";
    std::vector<float> values(job.dims.voxel_count() * (as_4d ? job.steps : 1));
    std::vector<uint8_t> packed;
    for (uint64_t size; in.read(reinterpret_cast<char*>(&size), sizeof size);) {
      packed.resize(size);
      in.read(reinterpret_cast<char*>(packed.data()), static_cast<std::streamsize>(size));
      zfp_field* field = as_4d ? zfp_field_4d(values.data(), zfp_type_float, job.dims.x, job.dims.y, job.dims.z, job.steps)
                               : zfp_field_3d(values.data(), zfp_type_float, job.dims.x, job.dims.y, job.dims.z);
      zfp_stream* zfp = zfp_stream_open(nullptr);
      if (job.tolerance < 0) zfp_stream_set_reversible(zfp);
      else zfp_stream_set_accuracy(zfp, job.tolerance);
      bitstream* stream = stream_open(packed.data(), packed.size());
      zfp_stream_set_bit_stream(zfp, stream);
      zfp_stream_rewind(zfp);
      const size_t used = zfp_decompress(zfp, field);
      stream_close(stream);
      zfp_stream_close(zfp);
      zfp_field_free(field);
      if (used == 0) return 1;
    }
    return 0;
  }
  return 2;
}

// Parent side: writes `parts` (ZFP fields get a u64 size prefix) to a temporary file, runs this
// program on it and returns the child's peak RSS in MiB (NaN if it failed).
double decoder_rss_mib(const DecoderJob& job, const std::vector<std::span<const uint8_t>>& parts) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("v4d-codec-compare-" + std::to_string(getpid()) + "." + job.codec);
  {
    std::ofstream out(path, std::ios::binary);
    for (auto part : parts) {
      const uint64_t size = part.size();
      if (job.codec.starts_with("zfp")) out.write(reinterpret_cast<const char*>(&size), sizeof size);
      out.write(reinterpret_cast<const char*>(part.data()), static_cast<std::streamsize>(part.size()));
    }
  }
  char number_buffer[5][32];
  std::snprintf(number_buffer[0], 32, "%u,%u,%u", job.dims.x, job.dims.y, job.dims.z);
  std::snprintf(number_buffer[1], 32, "%u", job.steps);
  std::snprintf(number_buffer[2], 32, "%llu", static_cast<unsigned long long>(job.volume_bytes));
  std::snprintf(number_buffer[3], 32, "%.17g", job.tolerance);
  std::string self = "/proc/self/exe", flag = "--decoder-rss", codec = job.codec, file = path.string();
  char* argv[] = {self.data(), flag.data(), codec.data(), file.data(), number_buffer[0], number_buffer[1],
                  number_buffer[2], number_buffer[3], nullptr};
  // The child prints its peak (kB) on stdout, a pipe here.
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return NAN;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  pid_t pid;
  double mib = NAN;
  const int spawned = posix_spawn(&pid, self.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  std::string report;
  for (char buffer[64]; ssize_t n = read(pipe_fds[0], buffer, sizeof buffer);) {
    if (n < 0) break;
    report.append(buffer, static_cast<size_t>(n));
  }
  close(pipe_fds[0]);
  if (spawned == 0) {
    int status = 0;
    unsigned long long kib = 0;
    if (waitpid(pid, &status, 0) == pid && WIFEXITED(status) && WEXITSTATUS(status) == 0 &&
        std::sscanf(report.c_str(), "%llu", &kib) == 1) {
      mib = static_cast<double>(kib) / 1024.0;
    }
  }
  std::filesystem::remove(path);
  return mib;
}

DecoderJob decoder_job(const Dataset& d, std::string codec, double tolerance = -1) {
  return {std::move(codec), d.seq->info().dims, d.seq->step_count(), d.seq->info().volume_bytes(), tolerance};
}

// Child: --decoder-rss CODEC FILE X,Y,Z STEPS VOLUME_BYTES TOLERANCE
int decoder_rss_child(char** argv) {
  DecoderJob job;
  job.codec = argv[2];
  unsigned long long volume_bytes = 0;
  if (std::sscanf(argv[4], "%u,%u,%u", &job.dims.x, &job.dims.y, &job.dims.z) != 3 ||
      std::sscanf(argv[5], "%u", &job.steps) != 1 || std::sscanf(argv[6], "%llu", &volume_bytes) != 1 ||
      std::sscanf(argv[7], "%lf", &job.tolerance) != 1) {
    return 2;
  }
  job.volume_bytes = volume_bytes;
  if (const int rc = decode_for_rss(job, argv[3]); rc != 0) return rc;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.starts_with("VmHWM:")) {
      std::printf("%s\n", line.c_str() + 6);  // "   1234 kB"
      return 0;
    }
  }
  return 1;
}

// Voxels as float (exact for ≤ 16-bit integers), and back with rounding and clamping.
std::vector<float> to_float(const v4d::Volume& v) {
  std::vector<float> f(v.voxel_count());
  for (uint64_t i = 0; i < v.voxel_count(); ++i) f[i] = static_cast<float>(v.value_at(i));
  return f;
}

void from_float(const float* f, v4d::Volume& v) {
  v4d::visit_voxel_type(v.type(), [&](auto tag) {
    using T = decltype(tag);
    auto out = v.voxels<T>();
    for (size_t i = 0; i < out.size(); ++i) {
      if constexpr (std::is_floating_point_v<T>) {
        out[i] = static_cast<T>(f[i]);
      } else {
        out[i] = static_cast<T>(std::clamp<double>(std::nearbyint(f[i]), std::numeric_limits<T>::min(),
                                                   std::numeric_limits<T>::max()));
      }
    }
  });
}

// ZFP over `count` fields of nx·ny·nz(·nw) floats; tolerance < 0 = reversible. Untimed (zero
// times) unless `timed`.
Row zfp_row(const Dataset& d, double tolerance, bool as_4d, bool timed = true) {
  Row row;
  row.codec = std::string("ZFP ") + (tolerance < 0 ? "reversible" : "accuracy") + (as_4d ? " 4D" : " 3D");
  const v4d::Dims dims = d.seq->info().dims;
  const uint32_t steps = d.seq->step_count();
  std::vector<float> all;
  for (uint32_t t = 0; t < steps; ++t) {
    auto f = to_float(d.seq->step(t));
    all.insert(all.end(), f.begin(), f.end());
  }
  const size_t per_field = as_4d ? all.size() : all.size() / steps;
  const size_t fields = as_4d ? 1 : steps;
  std::vector<std::vector<uint8_t>> packed(fields);
  auto make_field = [&](float* p) {
    return as_4d ? zfp_field_4d(p, zfp_type_float, dims.x, dims.y, dims.z, steps)
                 : zfp_field_3d(p, zfp_type_float, dims.x, dims.y, dims.z);
  };
  auto encode = [&] {
  row.bytes = 0;
  for (size_t i = 0; i < fields; ++i) {
    zfp_field* field = make_field(all.data() + i * per_field);
    zfp_stream* zfp = zfp_stream_open(nullptr);
    if (tolerance < 0) zfp_stream_set_reversible(zfp);
    else zfp_stream_set_accuracy(zfp, tolerance);
    packed[i].resize(zfp_stream_maximum_size(zfp, field));
    bitstream* stream = stream_open(packed[i].data(), packed[i].size());
    zfp_stream_set_bit_stream(zfp, stream);
    zfp_stream_rewind(zfp);
    packed[i].resize(zfp_compress(zfp, field));
    row.bytes += packed[i].size();
    stream_close(stream);
    zfp_stream_close(zfp);
    zfp_field_free(field);
  }
  };
  row.encode_s = timed ? best_seconds(encode) : (encode(), 0.0);
  std::vector<float> out(all.size());
  auto decode = [&] {
  for (size_t i = 0; i < fields; ++i) {
    zfp_field* field = make_field(out.data() + i * per_field);
    zfp_stream* zfp = zfp_stream_open(nullptr);
    if (tolerance < 0) zfp_stream_set_reversible(zfp);
    else zfp_stream_set_accuracy(zfp, tolerance);
    bitstream* stream = stream_open(packed[i].data(), packed[i].size());
    zfp_stream_set_bit_stream(zfp, stream);
    zfp_stream_rewind(zfp);
    zfp_decompress(zfp, field);
    stream_close(stream);
    zfp_stream_close(zfp);
    zfp_field_free(field);
  }
  };
  row.decode_s = timed ? best_seconds(decode) : (decode(), 0.0);
  if (timed) {
    row.rss_mib = decoder_rss_mib(decoder_job(d, as_4d ? "zfp4d" : "zfp3d", tolerance),
                                  std::vector<std::span<const uint8_t>>(packed.begin(), packed.end()));
  }
  std::vector<v4d::Volume> decoded(steps, v4d::Volume(dims, d.seq->info().type));
  for (uint32_t t = 0; t < steps; ++t) from_float(out.data() + size_t{t} * (all.size() / steps), decoded[t]);
  const auto e = error_of(d, decoded);
  row.max_abs = e.max_abs_error;
  row.psnr = e.psnr_db;
  return row;
}

// ZFP's fixed-accuracy mode keeps its error well under the tolerance (tol/4 to tol/7), so the
// same tolerance is not the same error. This row raises the tolerance, by bisection on a log
// scale, to the largest whose achieved max error still meets the bound: ZFP at its best ratio
// for the bound, as MVD is. Six halvings of [bound, 16·bound] end within 5 % of it. They run on
// the middle step alone (ZFP 3D codes every step on its own; each probe of the whole 356 MB
// series would cost 8 s), and the row on every step then backs the tolerance off, 5 % at a
// time, until the whole series meets the bound.
Row zfp_tuned_row(const Dataset& d, double bound) {
  Dataset probe;
  std::vector<v4d::Volume> middle;
  middle.push_back(d.seq->step(d.seq->step_count() / 2));
  probe.seq = std::move(v4d::InMemorySequence::create(d.seq->info(), std::move(middle))).value();
  const double step = std::pow(16.0, 1.0 / 64);
  double lo = bound, hi = bound * 16;
  for (int i = 0; i < 6; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (zfp_row(probe, mid, false, false).max_abs <= bound) lo = mid;
    else hi = mid;
  }
  while (lo > bound && zfp_row(d, lo, false, false).max_abs > bound) lo = std::max(bound, lo / step);
  Row best = zfp_row(d, lo, false);
  char name[96];
  std::snprintf(name, sizeof name, "ZFP accuracy 3D, tolerance %.3g (max error = bound)", lo);
  best.codec = name;
  return best;
}

Row byte_codec_row(const Dataset& d, const std::string& name, const char* rss_codec,
                   const std::function<std::vector<uint8_t>(const std::vector<uint8_t>&)>& pack,
                   const std::function<void(const std::vector<uint8_t>&, std::vector<uint8_t>&)>& unpack) {
  Row row;
  row.codec = name;
  std::vector<uint8_t> packed;
  row.encode_s = best_seconds([&] { packed = pack(d.raw); });
  row.bytes = packed.size();
  std::vector<uint8_t> out(d.raw.size());
  row.decode_s = best_seconds([&] { unpack(packed, out); });
  row.rss_mib = decoder_rss_mib(decoder_job(d, rss_codec), {packed});
  row.max_abs = out == d.raw ? 0 : INFINITY;
  return row;
}

// An MVD or DLLO row: `encode` makes the file in memory; Reader decodes it step by step, and once
// more after a seek to the middle step (what a viewer jumping into a series pays).
template <class Reader, class Encode>
Row container_row(const Dataset& d, std::string name, const char* rss_codec, Encode encode) {
  Row row;
  row.codec = std::move(name);
  std::vector<uint8_t> file;
  row.encode_s = best_seconds([&] { file = std::move(encode(*d.seq)).value(); });
  row.bytes = file.size();
  std::vector<v4d::Volume> decoded(d.seq->step_count());
  row.decode_s = best_seconds([&] {
    auto reader = Reader::open(v4d::make_memory_source(file));
    for (auto& v : decoded) {
      (void)(*reader)->next();
      (void)(*reader)->reconstruct(v);
    }
  });
  v4d::Volume middle;
  row.seek_s = best_seconds([&] {
    auto reader = Reader::open(v4d::make_memory_source(file));
    (void)(*reader)->seek(d.seq->step_count() / 2);
    (void)(*reader)->next();
    (void)(*reader)->reconstruct(middle);
  });
  row.rss_mib = decoder_rss_mib(decoder_job(d, rss_codec), {file});
  const auto e = error_of(d, decoded);
  row.max_abs = e.max_abs_error;
  row.psnr = e.psnr_db;
  return row;
}

std::string bound_label(v4d::ErrorMode mode, double bound, const char* share) {
  char label[64];
  if (mode == v4d::ErrorMode::kLossless) return "lossless";
  if (mode == v4d::ErrorMode::kNed) std::snprintf(label, sizeof label, "NED %.3g", bound);
  else std::snprintf(label, sizeof label, "max-abs %.0f (%s)", bound, share);
  return label;
}

Row mvd_row(const Dataset& d, v4d::ErrorMode mode, double bound, const char* share = "") {
  mvd::EncoderOptions o;
  o.mode = mode;
  o.error_bound = bound;
  return container_row<mvd::Reader>(d, "MVD " + bound_label(mode, bound, share), "mvd",
                                    [&](v4d::VolumeSequence& s) { return mvd::encode_to_memory(s, o); });
}

Row dllo_row(const Dataset& d, v4d::ErrorMode mode, double bound, const char* share = "") {
  dllo::EncoderOptions o;
  o.mode = mode;
  o.error_bound = bound;
  return container_row<dllo::Reader>(d, "DLLO " + bound_label(mode, bound, share), "dllo",
                                     [&](v4d::VolumeSequence& s) { return dllo::encode_to_memory(s, o); });
}

std::string number(double v, const char* format) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return "∞";
  char text[32];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

void print_rows(const Dataset& d, const std::vector<Row>& rows) {
  const double raw = static_cast<double>(d.raw.size());
  std::printf("\n### %s (%s, %u steps, %s, %.1f MB raw)\n\n", d.name.c_str(), v4d::to_string(d.seq->info().dims).c_str(),
              d.seq->step_count(), v4d::voxel_type_name(d.seq->info().type), raw / 1e6);
  std::printf("| codec | ratio | R %% | max abs error | PSNR dB | encode MB/s | decode MB/s | seek ms | decoder peak RSS MiB |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (const Row& r : rows) {
    std::printf("| %s | %.2f | %.1f | %.4g | %s | %.1f | %.1f | %s | %s |\n", r.codec.c_str(), raw / r.bytes,
                (1 - r.bytes / raw) * 100, r.max_abs, number(r.psnr, "%.2f").c_str(), raw / 1e6 / r.encode_s,
                raw / 1e6 / r.decode_s, number(r.seek_s * 1e3, "%.2f").c_str(), number(r.rss_mib, "%.1f").c_str());
  }
}

// The same rows as JSON (for bench/results/*.json), non-finite numbers as null.
nlohmann::json rows_json(const Dataset& d, const std::vector<Row>& rows) {
  auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"dataset", d.name},
                      {"dims", {d.seq->info().dims.x, d.seq->info().dims.y, d.seq->info().dims.z}},
                      {"steps", d.seq->step_count()},
                      {"voxel_type", v4d::voxel_type_name(d.seq->info().type)},
                      {"raw_bytes", d.raw.size()},
                      {"rows", nlohmann::json::array()}};
  for (const Row& r : rows) {
    j["rows"].push_back({{"codec", r.codec}, {"bytes", r.bytes}, {"max_abs_error", finite(r.max_abs)},
                         {"psnr_db", finite(r.psnr)}, {"encode_s", r.encode_s}, {"decode_s", r.decode_s},
                         {"seek_s", finite(r.seek_s)}, {"decoder_peak_rss_mib", finite(r.rss_mib)}});
  }
  return j;
}

nlohmann::json run(Dataset& d) {
  for (uint32_t t = 0; t < d.seq->step_count(); ++t) {
    auto b = d.seq->step(t).bytes();
    d.raw.insert(d.raw.end(), b.begin(), b.end());
  }
  v4d::ErrorAccumulator range;
  for (uint32_t t = 0; t < d.seq->step_count(); ++t) (void)range.add(d.seq->step(t), d.seq->step(t));
  d.range = range.stats().ref_max - range.stats().ref_min;
  const double bound = std::floor(0.01 * d.range);
  std::vector<Row> rows;
  rows.push_back(byte_codec_row(d, "zlib -6 (.nii.gz)", "zlib", [](const auto& in) { return *v4d::deflate_compress(in, 6); },
                                [](const auto& in, auto& out) { (void)v4d::inflate_exact(in, out); }));
  for (int level : {3, 19}) {
    rows.push_back(byte_codec_row(
        d, "zstd -" + std::to_string(level) + " -T2", "zstd",
        [level](const auto& in) {
          // Both cores, as `zstd -T2` (its output does not depend on the worker count).
          ZSTD_CCtx* cctx = ZSTD_createCCtx();
          ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, level);
          ZSTD_CCtx_setParameter(cctx, ZSTD_c_nbWorkers, 2);
          std::vector<uint8_t> out(ZSTD_compressBound(in.size()));
          out.resize(ZSTD_compress2(cctx, out.data(), out.size(), in.data(), in.size()));
          ZSTD_freeCCtx(cctx);
          return out;
        },
        [](const auto& in, auto& out) { ZSTD_decompress(out.data(), out.size(), in.data(), in.size()); }));
  }
  rows.push_back(zfp_row(d, -1, false));
  rows.push_back(mvd_row(d, v4d::ErrorMode::kLossless, 0));
  rows.push_back(dllo_row(d, v4d::ErrorMode::kLossless, 0));
  rows.push_back(zfp_row(d, bound, false));
  rows.push_back(zfp_row(d, bound, true));
  // The lossy settings of the benchmarks issue: 0.5 %, 1 % and 2 % of the value range, then the
  // thesis's NED threshold.
  for (auto [share, label] : {std::pair{0.005, "0.5 %"}, std::pair{0.01, "1 %"}, std::pair{0.02, "2 %"}}) {
    const double b = std::floor(share * d.range);
    rows.push_back(zfp_tuned_row(d, b));
    rows.push_back(mvd_row(d, v4d::ErrorMode::kMaxAbs, b, label));
    rows.push_back(dllo_row(d, v4d::ErrorMode::kMaxAbs, b, label));
  }
  rows.push_back(mvd_row(d, v4d::ErrorMode::kNed, 0.1));
  rows.push_back(dllo_row(d, v4d::ErrorMode::kNed, 0.1));
  print_rows(d, rows);
  std::printf("\nZFP 3D/4D fixed-accuracy rows at max-abs %.0f stored units (1%% of the value range %.0f). "
              "Decoder peak RSS: a child process streaming the file step by step (ZFP 4D: the whole array); "
              "one that decodes nothing peaks at %.1f MiB; one step is %.1f MiB.\n",
              bound, d.range, decoder_rss_mib(decoder_job(d, "none"), {}),
              static_cast<double>(d.seq->info().volume_bytes()) / (1 << 20));
  return rows_json(d, rows);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 8 && std::strcmp(argv[1], "--decoder-rss") == 0) return decoder_rss_child(argv);
  v4d::Dims dims{160, 160, 48};
  uint32_t steps = 8;
  std::vector<std::string> files;
  std::vector<std::pair<v4d::PhantomKind, std::array<unsigned, 4>>> datasets;  // --dataset
  std::string json_path;
  bool phantoms = true;
  for (int i = 1; i < argc; ++i) {
    unsigned x, y, z, t;
    char kind[16];
    if (std::strcmp(argv[i], "--no-phantoms") == 0) {
      phantoms = false;
    } else if (std::strcmp(argv[i], "--json") == 0 && i + 1 < argc) {
      json_path = argv[++i];
    } else if (std::strcmp(argv[i], "--size") == 0 && i + 1 < argc) {
      if (std::sscanf(argv[++i], "%u,%u,%u,%u", &x, &y, &z, &t) == 4) dims = {x, y, z}, steps = t;
    } else if (std::strcmp(argv[i], "--dataset") == 0 && i + 1 < argc &&
               std::sscanf(argv[++i], "%15[a-z]:%u,%u,%u,%u", kind, &x, &y, &z, &t) == 5) {
      auto k = v4d::parse_phantom_kind(kind);
      if (!k.ok()) {
        std::fprintf(stderr, "%s\n", k.status().to_string().c_str());
        return 2;
      }
      datasets.push_back({*k, {x, y, z, t}});
    } else {
      files.emplace_back(argv[i]);
    }
  }
  if (datasets.empty() && phantoms) {
    for (auto kind : {v4d::PhantomKind::kVessels, v4d::PhantomKind::kHeart, v4d::PhantomKind::kAbdomen}) {
      datasets.push_back({kind, {dims.x, dims.y, dims.z, steps}});
    }
  }
  std::printf("## Compression, MVD and DLLO against zlib, zstd and ZFP (same process, same voxels)\n");
  nlohmann::json results = nlohmann::json::array();
  for (const auto& [kind, size] : datasets) {
    v4d::PhantomOptions o;
    o.kind = kind;
    o.dims = {size[0], size[1], size[2]};
    o.steps = size[3];
    Dataset d;
    d.name = std::string("phantom ") + v4d::phantom_kind_name(kind);
    d.seq = std::move(v4d::read_all(**v4d::make_phantom(o))).value();
    results.push_back(run(d));
  }
  for (const auto& f : files) {
    auto seq = v4d::open_nifti(f);
    if (!seq.ok()) {
      std::fprintf(stderr, "%s\n", seq.status().to_string().c_str());
      return 1;
    }
    Dataset d;
    d.name = std::filesystem::path(f).filename().string();
    d.seq = std::move(v4d::read_all(**seq)).value();
    results.push_back(run(d));
  }
  if (!json_path.empty()) {
    const std::string text = results.dump(1) + "\n";
    if (auto s = v4d::write_file_atomically(json_path, {reinterpret_cast<const uint8_t*>(text.data()), text.size()});
        !s.ok()) {
      std::fprintf(stderr, "%s\n", s.to_string().c_str());
      return 1;
    }
  }
  return 0;
}
