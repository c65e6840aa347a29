#include <algorithm>
#include <cmath>
#include <optional>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "args.h"
#include "command_io.h"
#include "commands.h"
#include "dllo/reader.h"
#include "mvd/reader.h"
#include "sequence_input.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {
namespace {

void print_volume_info(const VolumeInfo& info, uint32_t steps) {
  std::printf("dims:        %s\n", to_string(info.dims).c_str());
  std::printf("steps:       %u\n", steps);
  std::printf("voxel type:  %s\n", voxel_type_name(info.type));
  std::printf("spacing:     %.9g x %.9g x %.9g %s\n", info.spacing[0], info.spacing[1], info.spacing[2],
              spatial_unit_name(info.spatial_unit));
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
  for (const auto& [key, value] : info.metadata) std::printf("metadata:    %s = %s\n", key.c_str(), value.c_str());
}

// The geometry fields every report has.
nlohmann::json volume_json(const VolumeInfo& v, uint32_t steps) {
  nlohmann::json j;
  j["dims"] = {v.dims.x, v.dims.y, v.dims.z};
  j["steps"] = steps;
  j["voxel_type"] = voxel_type_name(v.type);
  j["spacing"] = v.spacing;
  j["spatial_unit"] = spatial_unit_name(v.spatial_unit);
  j["voxel_to_world"] = v.voxel_to_world;
  j["time_step"] = v.time_step;
  j["time_unit"] = time_unit_name(v.time_unit);
  j["time_offset"] = v.time_offset;
  j["scale_slope"] = v.scale_slope;
  j["scale_intercept"] = v.scale_intercept;
  j["data_bytes"] = v.volume_bytes() * steps;
  j["metadata"] = v.metadata;
  return j;
}

// Steps the file declares that no GOV found holds: a file cut short, or GOVs lost to damage.
template <class FileInfo>
Status check_declared_steps(const FileInfo& fi) {
  uint64_t found = 0;
  for (const auto& g : fi.govs) found += g.step_count;
  V4D_RETURN_ERROR_IF(fi.govs.empty(), ErrorCode::kCorrupt, "no intact GOV: the file holds no step");
  V4D_RETURN_ERROR_IF(found < fi.step_count, ErrorCode::kTruncated,
                      "the file declares " + std::to_string(fi.step_count) + " steps, its GOVs hold " +
                          std::to_string(found));
  return ok_status();
}

// A max-abs bound in physical units too, where the file scales its values: |slope| · bound.
std::optional<double> physical_bound(ErrorMode mode, double bound, const VolumeInfo& v) {
  if (mode != ErrorMode::kMaxAbs || v.scale_slope == 0 || v.scale_slope == 1) return std::nullopt;
  return std::fabs(v.scale_slope) * bound;
}

void print_error_bound(const char* mode_name, ErrorMode mode, double bound, const VolumeInfo& v) {
  std::printf("error bound: %s %.9g", mode_name, bound);
  if (auto physical = physical_bound(mode, bound, v)) {
    std::printf(" stored units, %.9g in physical units (scl_slope %.9g)", *physical, v.scale_slope);
  }
  std::printf("\n");
}

// The JSON fields both container reports start with.
template <class FileInfo>
nlohmann::json container_json(const std::string& path, const char* format, const FileInfo& fi) {
  nlohmann::json j = volume_json(fi.volume, fi.step_count);
  j["file"] = path;
  j["format"] = format;
  j["version"] = "1." + std::to_string(fi.version_minor);
  j["file_size"] = fi.file_size;
  j["error_mode"] = error_mode_name(fi.error_mode);
  j["error_bound"] = fi.error_bound;
  if (auto physical = physical_bound(fi.error_mode, fi.error_bound, fi.volume)) j["error_bound_physical"] = *physical;
  j["gov_length"] = fi.gov_length;
  j["gov_count"] = fi.govs.size();
  j["index_rebuilt"] = fi.index_rebuilt;
  return j;
}

// `shown`: the name to print (the path may be a copy of standard input).
int mvd_info(const std::string& path, const std::string& shown, bool json) {
  constexpr const char* kName = "info";
  auto reader = mvd::Reader::open(path);
  if (!reader.ok()) return fail(kName, reader.status());
  mvd::Reader& r = **reader;
  const mvd::FileInfo& fi = r.info();
  nlohmann::json steps = nlohmann::json::array();
  uint64_t homogeneous = 0, voxels = 0, empty = 0, peak_live = 0;
  Status status;
  for (const mvd::GovInfo& g : fi.govs) {
    status = r.seek(g.first_step);
    for (uint32_t t = 0; t < g.step_count && status.ok(); ++t) {
      auto frame = r.next();
      if (!frame.ok()) {
        status = frame.status();
        break;
      }
      uint64_t empty_here = 0;
      for (uint32_t e : (*frame)->table) empty_here += e == mvd::kEmptyBlock;
      homogeneous += (*frame)->new_homogeneous;
      voxels += (*frame)->new_voxels;
      empty += empty_here;
      peak_live = std::max(peak_live, r.live_bytes());
      steps.push_back({{"step", (*frame)->step}, {"bytes", (*frame)->record_size},
                       {"live_keyblock_bytes", r.live_bytes()},
                       {"new_homogeneous", (*frame)->new_homogeneous}, {"new_voxels", (*frame)->new_voxels},
                       {"empty_blocks", empty_here}});
    }
    if (!status.ok()) break;
  }
  if (status.ok()) status = check_declared_steps(fi);
  const VolumeInfo& v = fi.volume;
  if (json) {
    nlohmann::json j = container_json(shown, "mvd", fi);
    j["block"] = {fi.block.x, fi.block.y, fi.block.z};
    j["govs"] = nlohmann::json::array();
    for (const auto& g : fi.govs) {
      j["govs"].push_back({{"offset", g.offset}, {"bytes", g.size}, {"first_step", g.first_step},
                           {"step_count", g.step_count}, {"keyblocks", g.keyblock_count}});
    }
    j["keyblocks"] = {{"homogeneous", homogeneous}, {"voxels", voxels}, {"empty_block_uses", empty}};
    j["peak_live_keyblock_bytes"] = peak_live;
    j["steps_detail"] = steps;
    if (!status.ok()) j["error"] = status.to_string();
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("file:        %s (MVD 1.%u, %llu bytes)\n", shown.c_str(), fi.version_minor,
                static_cast<unsigned long long>(fi.file_size));
    print_volume_info(v, fi.step_count);
    print_error_bound(mvd::error_mode_name(fi.error_mode), fi.error_mode, fi.error_bound, v);
    std::printf("blocks:      %ux%ux%u, %llu per step\n", fi.block.x, fi.block.y, fi.block.z,
                static_cast<unsigned long long>(r.block_count()));
    std::printf("GOVs:        %zu of up to %u steps%s\n", fi.govs.size(), fi.gov_length,
                fi.index_rebuilt ? " (index rebuilt by scanning)" : "");
    for (const auto& g : fi.govs) {
      std::printf("  steps %u..%u: %llu bytes at %llu, %u KeyBlocks\n", g.first_step, g.first_step + g.step_count - 1,
                  static_cast<unsigned long long>(g.size), static_cast<unsigned long long>(g.offset), g.keyblock_count);
    }
    std::printf("KeyBlocks:   %llu with voxels, %llu homogeneous; %llu empty block uses\n",
                static_cast<unsigned long long>(voxels), static_cast<unsigned long long>(homogeneous),
                static_cast<unsigned long long>(empty));
    std::printf("live pool:   at most %llu bytes of KeyBlock voxels held while streaming\n",
                static_cast<unsigned long long>(peak_live));
    for (const auto& s : steps) {
      std::printf("  step %u: %llu bytes\n", s["step"].get<uint32_t>(), static_cast<unsigned long long>(s["bytes"].get<uint64_t>()));
    }
  }
  if (!status.ok()) return fail(kName, status);
  return kExitOk;
}

const char* step_kind_name(dllo::StepKind kind) {
  switch (kind) {
    case dllo::StepKind::kKeyFrame: return "key frame";
    case dllo::StepKind::kDelta: return "dLLO";
    case dllo::StepKind::kDense: return "dense";
  }
  return "invalid";
}

// `shown`: the name to print (the path may be a copy of standard input).
int dllo_info(const std::string& path, const std::string& shown, bool json) {
  constexpr const char* kName = "info";
  auto reader = dllo::Reader::open(path);
  if (!reader.ok()) return fail(kName, reader.status());
  dllo::Reader& r = **reader;
  const dllo::FileInfo& fi = r.info();
  nlohmann::json steps = nlohmann::json::array();
  Status status;
  for (const dllo::GovInfo& g : fi.govs) {
    status = r.seek(g.first_step);
    for (uint32_t t = 0; t < g.step_count && status.ok(); ++t) {
      auto frame = r.next();
      if (!frame.ok()) {
        status = frame.status();
        break;
      }
      uint64_t homogeneous = 0, voxels = 0;
      for (const auto& [order, leaf] : r.leaves()) (leaf.kind == dllo::LeafKind::kVoxels ? voxels : homogeneous)++;
      steps.push_back({{"step", (*frame)->step}, {"kind", step_kind_name((*frame)->kind)},
                       {"bytes", (*frame)->record_bytes}, {"changed_octants", (*frame)->changed.size()},
                       {"pseudo_empty", (*frame)->pseudo_empty}, {"homogeneous_leaves", homogeneous},
                       {"voxel_leaves", voxels}});
    }
    if (!status.ok()) break;
  }
  if (status.ok()) status = check_declared_steps(fi);
  const VolumeInfo& v = fi.volume;
  const dllo::Forest& f = r.forest();
  if (json) {
    nlohmann::json j = container_json(shown, "dllo", fi);
    j["root_edge"] = f.root_edge();
    j["roots"] = {f.root_grid().x, f.root_grid().y, f.root_grid().z};
    j["min_leaf_edge"] = 1u << fi.min_leaf_level;
    j["levels"] = f.max_depth() + 1;
    j["background"] = fi.background;
    j["govs"] = nlohmann::json::array();
    for (const auto& g : fi.govs) {
      j["govs"].push_back({{"offset", g.offset}, {"bytes", g.size}, {"first_step", g.first_step},
                           {"step_count", g.step_count}, {"octants", g.octant_count}});
    }
    j["steps_detail"] = steps;
    if (!status.ok()) j["error"] = status.to_string();
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("file:        %s (DLLO 1.%u, %llu bytes)\n", shown.c_str(), fi.version_minor,
                static_cast<unsigned long long>(fi.file_size));
    print_volume_info(v, fi.step_count);
    print_error_bound(error_mode_name(fi.error_mode), fi.error_mode, fi.error_bound, v);
    std::printf("octree:      roots of %u³ (%ux%ux%u), leaves from %u³, %u levels, background %.9g\n",
                f.root_edge(), f.root_grid().x, f.root_grid().y, f.root_grid().z, 1u << fi.min_leaf_level,
                f.max_depth() + 1, fi.background);
    std::printf("GOVs:        %zu of up to %u steps%s\n", fi.govs.size(), fi.gov_length,
                fi.index_rebuilt ? " (index rebuilt by scanning)" : "");
    for (const auto& g : fi.govs) {
      std::printf("  steps %u..%u: %llu bytes at %llu, %u octant records\n", g.first_step,
                  g.first_step + g.step_count - 1, static_cast<unsigned long long>(g.size),
                  static_cast<unsigned long long>(g.offset), g.octant_count);
    }
    for (const auto& s : steps) {
      std::printf("  step %u: %s, %llu bytes, %llu octants changed (%u pseudo-empty); leaves: %llu homogeneous, "
                  "%llu with voxels\n",
                  s["step"].get<uint32_t>(), s["kind"].get<std::string>().c_str(),
                  static_cast<unsigned long long>(s["bytes"].get<uint64_t>()),
                  static_cast<unsigned long long>(s["changed_octants"].get<uint64_t>()),
                  s["pseudo_empty"].get<uint32_t>(),
                  static_cast<unsigned long long>(s["homogeneous_leaves"].get<uint64_t>()),
                  static_cast<unsigned long long>(s["voxel_leaves"].get<uint64_t>()));
    }
  }
  if (!status.ok()) return fail(kName, status);
  return kExitOk;
}

}  // namespace

int run_info(int argc, char** argv) {
  constexpr const char* kName = "info";
  auto args = Args::parse(argc, argv, {}, {"--json"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  if (args->positional().size() != 1) return usage_error(kName, "expected one FILE");
  const std::string& named = args->positional()[0];
  StdinSpool spool;
  auto path = spool.path_for(named);
  if (!path.ok()) return fail(kName, path.status());
  const bool json = args->has("--json");
  if (is_mvd_path(*path)) return mvd_info(*path, named, json);
  if (is_dllo_path(*path)) return dllo_info(*path, named, json);
  auto source = open_sequence(*path);
  spool.release();
  if (!source.ok()) return fail(kName, source.status());
  const VolumeInfo& info = (*source)->info();
  if (json) {
    nlohmann::json j = volume_json(info, (*source)->step_count());
    j["file"] = named;
    j["format"] = sequence_file_format(*path).value() == SequenceFileFormat::kNifti ? "nifti" : "raw";
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  std::printf("file:        %s\n", named.c_str());
  print_volume_info(info, (*source)->step_count());
  return kExitOk;
}

}  // namespace v4d::cli
