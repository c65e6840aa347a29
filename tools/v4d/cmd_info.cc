#include <cstdio>

#include "args.h"
#include "commands.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {

int run_info(int argc, char** argv) {
  constexpr const char* kName = "info";
  auto args = Args::parse(argc, argv, {});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (args->positional().size() != 1) return usage_error(kName, "expected one FILE");
  auto source = open_sequence(args->positional()[0]);
  if (!source.ok()) return fail(kName, source.status());
  const VolumeInfo& info = (*source)->info();
  const uint32_t steps = (*source)->step_count();
  std::printf("file:        %s\n", args->positional()[0].c_str());
  std::printf("dims:        %s\n", to_string(info.dims).c_str());
  std::printf("steps:       %u\n", steps);
  std::printf("voxel type:  %s\n", voxel_type_name(info.type));
  std::printf("spacing:     %.9g x %.9g x %.9g %s\n", info.spacing[0], info.spacing[1],
              info.spacing[2], spatial_unit_name(info.spatial_unit));
  std::printf("time step:   %.9g %s (offset %.9g)\n", info.time_step, time_unit_name(info.time_unit),
              info.time_offset);
  if (info.scale_slope != 0) {
    std::printf("scaling:     value = %.9g * stored + %.9g\n", info.scale_slope, info.scale_intercept);
  } else {
    std::printf("scaling:     none\n");
  }
  for (int r = 0; r < 4; ++r) {
    std::printf("%s [%12.6g %12.6g %12.6g %12.6g]\n", r == 0 ? "affine:     " : "            ",
                info.voxel_to_world[r][0], info.voxel_to_world[r][1], info.voxel_to_world[r][2],
                info.voxel_to_world[r][3]);
  }
  std::printf("data size:   %llu bytes (%llu per step)\n",
              static_cast<unsigned long long>(info.volume_bytes() * steps),
              static_cast<unsigned long long>(info.volume_bytes()));
  for (const auto& [key, value] : info.metadata) {
    std::printf("metadata:    %s = %s\n", key.c_str(), value.c_str());
  }
  return kExitOk;
}

}  // namespace v4d::cli
