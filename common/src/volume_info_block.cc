#include "v4d/volume_info_block.h"

#include <cmath>

#include <string>

namespace v4d {

void write_volume_info_block(ByteWriter& w, const VolumeInfo& info) {
  for (double s : info.spacing) w.f64(s);
  w.u8(static_cast<uint8_t>(info.spatial_unit));
  w.u8(static_cast<uint8_t>(info.time_unit));
  w.zeros(6);  // reserved
  for (const auto& row : info.voxel_to_world) {
    for (double v : row) w.f64(v);
  }
  w.f64(info.time_step);
  w.f64(info.time_offset);
  w.f64(info.scale_slope);
  w.f64(info.scale_intercept);
  w.u32(static_cast<uint32_t>(info.metadata.size()));
  for (const auto& [key, value] : info.metadata) {
    w.u32(static_cast<uint32_t>(key.size()));
    w.bytes({reinterpret_cast<const uint8_t*>(key.data()), key.size()});
    w.u32(static_cast<uint32_t>(value.size()));
    w.bytes({reinterpret_cast<const uint8_t*>(value.data()), value.size()});
  }
}

void read_volume_info_block(ByteReader& r, VolumeInfo& info) {
  // Each number is checked where it was read, so that an error names its field and offset.
  auto number = [&r](const char* field, bool (*valid)(double), const char* message) {
    const uint64_t at = r.offset();
    const double v = r.f64(field);
    if (r.ok()) r.check_at(valid(v), ErrorCode::kCorrupt, at, field, message);
    return v;
  };
  auto finite = [](double v) { return std::isfinite(v); };
  for (double& s : info.spacing) {
    s = number("spacing", [](double v) { return std::isfinite(v) && v > 0; }, "voxel spacing must be finite and positive");
  }
  const uint8_t spatial_unit = r.u8("spatial_unit");
  const uint8_t time_unit = r.u8("time_unit");
  for (int i = 0; i < 6; ++i) r.reserved_zero(r.u8("reserved1"), "reserved1");
  for (auto& row : info.voxel_to_world) {
    for (double& v : row) v = number("voxel_to_world", finite, "voxel-to-world affine has a non-finite entry");
  }
  info.time_step = number("time_step", [](double v) { return std::isfinite(v) && v >= 0; },
                          "time step must be finite and non-negative");
  info.time_offset = number("time_offset", finite, "time offset must be finite");
  info.scale_slope = number("scale_slope", finite, "value scaling must be finite");
  info.scale_intercept = number("scale_intercept", finite, "value scaling must be finite");
  r.check(spatial_unit <= 3 && time_unit <= 6, ErrorCode::kCorrupt, "units", "unknown unit code");
  if (!r.ok()) return;
  info.spatial_unit = static_cast<SpatialUnit>(spatial_unit);
  info.time_unit = static_cast<TimeUnit>(time_unit);
  const uint32_t count = r.u32("metadata_count");
  // Each entry takes at least 8 bytes: a count above what is left is corrupt.
  r.check(uint64_t{count} * 8 <= r.remaining(), ErrorCode::kCorrupt, "metadata_count",
          "more metadata entries than the header can hold");
  for (uint32_t i = 0; i < count && r.ok(); ++i) {
    auto key = r.bytes(r.u32("metadata_key_size"), "metadata_key");
    auto value = r.bytes(r.u32("metadata_value_size"), "metadata_value");
    if (!r.ok()) break;
    std::string k(key.begin(), key.end());
    r.check(!info.metadata.contains(k), ErrorCode::kCorrupt, "metadata_key", "duplicate metadata key");
    info.metadata[k] = std::string(value.begin(), value.end());
  }
}

}  // namespace v4d
