// libFuzzer target for the input path of every tool: NIfTI (.nii, .nii.gz) and raw + JSON.
// The first input byte picks the container; the rest becomes the file(s). Every step is read,
// so header validation, size checks and streaming are all exercised. Allocation is capped by
// ReadOptions so that a hostile header shows up as an error, not as an out-of-memory kill.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "v4d/sequence_io.h"

namespace {

const std::filesystem::path& work_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("v4d-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

void write(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t mode = data[0] % 3;
  ++data, --size;
  std::filesystem::path input;
  switch (mode) {
    case 0: input = work_dir() / "in.nii"; write(input, data, size); break;
    case 1: input = work_dir() / "in.nii.gz"; write(input, data, size); break;
    default: {
      // Sidecar text up to the first NUL, raw voxels after it.
      size_t split = 0;
      while (split < size && data[split] != 0) ++split;
      input = work_dir() / "in.json";
      write(input, data, split);
      const size_t rest = split < size ? split + 1 : size;
      write(work_dir() / "in.raw", data + rest, size - rest);
      break;
    }
  }
  v4d::ReadOptions options;
  options.max_volume_bytes = 64u << 20;
  options.allow_non_finite = (size & 1) != 0;
  auto seq = v4d::open_sequence(input, options);
  if (!seq.ok()) return 0;
  v4d::Volume v;
  for (uint32_t t = 0; t < (*seq)->step_count() && t < 64; ++t) {
    if (!(*seq)->read_step(t, v).ok()) break;
  }
  return 0;
}
