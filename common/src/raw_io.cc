#include "v4d/raw_io.h"

#include <bit>
#include <nlohmann/json.hpp>
#include <string>

#include "v4d/atomic_file.h"
#include "v4d/byte_source.h"
#include "v4d/checked_math.h"

namespace v4d {
namespace {

static_assert(std::endian::native == std::endian::little,
              "raw files are little-endian; a big-endian port must byte-swap here");

using nlohmann::json;

constexpr int kSidecarVersion = 1;

Status sidecar_error(const std::filesystem::path& path, const std::string& field,
                     const std::string& message) {
  return Status(ErrorCode::kCorrupt, "'" + path.string() + "': " + message, -1, field);
}

// Reads the VolumeInfo and step count out of a parsed sidecar; every field is type-checked.
Status parse_sidecar(const json& j, const std::filesystem::path& path, VolumeInfo& info,
                     uint32_t& steps, std::filesystem::path& data_path) {
  auto require = [&](const char* key, bool (json::*is)() const noexcept) -> Status {
    if (!j.contains(key)) return sidecar_error(path, key, std::string("missing \"") + key + "\"");
    if (!(j[key].*is)()) return sidecar_error(path, key, std::string("\"") + key + "\" has the wrong type");
    return ok_status();
  };
  V4D_RETURN_ERROR_IF(!j.is_object(), ErrorCode::kCorrupt, "'" + path.string() + "' is not a JSON object");
  V4D_RETURN_IF_ERROR(require("format", &json::is_string));
  V4D_RETURN_ERROR_IF(j["format"] != "v4d-raw", ErrorCode::kCorrupt,
                      "'" + path.string() + "': format is not \"v4d-raw\"", -1, "format");
  if (j.contains("version")) {
    V4D_RETURN_IF_ERROR(require("version", &json::is_number_integer));
    V4D_RETURN_ERROR_IF(j["version"].get<int64_t>() != kSidecarVersion, ErrorCode::kUnsupported,
                        "'" + path.string() + "': sidecar version " +
                            j["version"].dump() + " (this v4d reads version 1)",
                        -1, "version");
  }
  V4D_RETURN_IF_ERROR(require("dims", &json::is_array));
  V4D_RETURN_IF_ERROR(require("steps", &json::is_number_unsigned));
  V4D_RETURN_IF_ERROR(require("voxel_type", &json::is_string));
  const json& dims = j["dims"];
  V4D_RETURN_ERROR_IF(dims.size() != 3, ErrorCode::kCorrupt,
                      "'" + path.string() + "': dims must have 3 entries", -1, "dims");
  uint32_t d[3];
  for (int i = 0; i < 3; ++i) {
    V4D_RETURN_ERROR_IF(!dims[i].is_number_unsigned() || dims[i].get<uint64_t>() < 1 ||
                            dims[i].get<uint64_t>() > UINT32_MAX,
                        ErrorCode::kCorrupt,
                        "'" + path.string() + "': dims must be integers in 1..2^32-1", -1, "dims");
    d[i] = static_cast<uint32_t>(dims[i].get<uint64_t>());
  }
  info.dims = Dims{d[0], d[1], d[2]};
  const uint64_t s = j["steps"].get<uint64_t>();
  V4D_RETURN_ERROR_IF(s < 1 || s > UINT32_MAX, ErrorCode::kCorrupt,
                      "'" + path.string() + "': steps must be in 1..2^32-1", -1, "steps");
  steps = static_cast<uint32_t>(s);
  {
    auto type = parse_voxel_type(j["voxel_type"].get<std::string>());
    if (!type.ok()) return sidecar_error(path, "voxel_type", type.status().message());
    info.type = *type;
  }
  if (j.contains("byte_order")) {
    V4D_RETURN_ERROR_IF(j["byte_order"] != "little", ErrorCode::kUnsupported,
                        "'" + path.string() + "': only little-endian raw data is supported", -1,
                        "byte_order");
  }
  auto number = [&](const char* key, double& out) -> Status {
    if (!j.contains(key)) return ok_status();
    V4D_RETURN_IF_ERROR(require(key, &json::is_number));
    out = j[key].get<double>();
    return ok_status();
  };
  if (j.contains("spacing")) {
    const json& sp = j["spacing"];
    V4D_RETURN_ERROR_IF(!sp.is_array() || sp.size() != 3, ErrorCode::kCorrupt,
                        "'" + path.string() + "': spacing must have 3 numbers", -1, "spacing");
    for (int i = 0; i < 3; ++i) {
      V4D_RETURN_ERROR_IF(!sp[i].is_number(), ErrorCode::kCorrupt,
                          "'" + path.string() + "': spacing must have 3 numbers", -1, "spacing");
      info.spacing[i] = sp[i].get<double>();
    }
    info.voxel_to_world = scaling_affine(info.spacing);
  }
  if (j.contains("voxel_to_world")) {
    const json& a = j["voxel_to_world"];
    bool ok = a.is_array() && a.size() == 4;
    for (size_t r = 0; ok && r < 4; ++r) {
      ok = a[r].is_array() && a[r].size() == 4;
      for (size_t c = 0; ok && c < 4; ++c) {
        ok = a[r][c].is_number();
        if (ok) info.voxel_to_world[r][c] = a[r][c].get<double>();
      }
    }
    V4D_RETURN_ERROR_IF(!ok, ErrorCode::kCorrupt,
                        "'" + path.string() + "': voxel_to_world must be 4 rows of 4 numbers", -1,
                        "voxel_to_world");
  }
  for (auto [key, parse] : {std::pair{"spatial_unit", true}, std::pair{"time_unit", false}}) {
    if (!j.contains(key)) continue;
    V4D_RETURN_IF_ERROR(require(key, &json::is_string));
    const std::string name = j[key].get<std::string>();
    if (parse) {
      auto u = parse_spatial_unit(name);
      if (!u.ok()) return sidecar_error(path, key, u.status().message());
      info.spatial_unit = *u;
    } else {
      auto u = parse_time_unit(name);
      if (!u.ok()) return sidecar_error(path, key, u.status().message());
      info.time_unit = *u;
    }
  }
  V4D_RETURN_IF_ERROR(number("time_step", info.time_step));
  V4D_RETURN_IF_ERROR(number("time_offset", info.time_offset));
  V4D_RETURN_IF_ERROR(number("scale_slope", info.scale_slope));
  V4D_RETURN_IF_ERROR(number("scale_intercept", info.scale_intercept));
  if (j.contains("metadata")) {
    V4D_RETURN_IF_ERROR(require("metadata", &json::is_object));
    for (const auto& [key, value] : j["metadata"].items()) {
      V4D_RETURN_ERROR_IF(!value.is_string(), ErrorCode::kCorrupt,
                          "'" + path.string() + "': metadata values must be strings", -1,
                          "metadata");
      info.metadata[key] = value.get<std::string>();
    }
  }
  std::filesystem::path data = path;
  data.replace_extension(".raw");
  if (j.contains("data")) {
    V4D_RETURN_IF_ERROR(require("data", &json::is_string));
    data = path.parent_path() / j["data"].get<std::string>();
  }
  data_path = data;
  Status valid = info.validate();
  if (!valid.ok()) return valid.with_context("'" + path.string() + "'");
  return ok_status();
}

class RawSequence final : public VolumeSequence {
 public:
  RawSequence(std::unique_ptr<ByteSource> data, VolumeInfo info, uint32_t steps, std::filesystem::path data_path,
              ReadOptions options)
      : data_(std::move(data)), info_(std::move(info)), steps_(steps), data_path_(std::move(data_path)),
        options_(options) {}

  const VolumeInfo& info() const override { return info_; }
  uint32_t step_count() const override { return steps_; }

  Status read_step(uint32_t t, Volume& out) override {
    V4D_RETURN_ERROR_IF(t >= steps_, ErrorCode::kNotFound,
                        "step " + std::to_string(t) + " of " + std::to_string(steps_));
    out.reshape(info_.dims, info_.type);
    Status read = data_->read(uint64_t{t} * out.byte_size(), out.bytes());
    if (!read.ok()) return read.with_context("'" + data_path_.string() + "', step " + std::to_string(t));
    return check_finite(out, t, options_);
  }

 private:
  std::unique_ptr<ByteSource> data_;
  VolumeInfo info_;
  uint32_t steps_;
  std::filesystem::path data_path_;
  ReadOptions options_;
};

}  // namespace

Result<std::unique_ptr<VolumeSequence>> open_raw(const std::filesystem::path& sidecar_path,
                                                 const ReadOptions& options) {
  V4D_ASSIGN_OR_RETURN(std::vector<uint8_t> text, read_file(sidecar_path, uint64_t{16} << 20));
  json j = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  V4D_RETURN_ERROR_IF(j.is_discarded(), ErrorCode::kCorrupt,
                      "'" + sidecar_path.string() + "' is not valid JSON");
  VolumeInfo info;
  uint32_t steps = 0;
  std::filesystem::path data_path;
  V4D_RETURN_IF_ERROR(parse_sidecar(j, sidecar_path, info, steps, data_path));

  const uint64_t limit = effective_max_volume_bytes(options);
  V4D_RETURN_ERROR_IF(info.volume_bytes() > limit, ErrorCode::kLimitExceeded,
                      "one volume needs " + std::to_string(info.volume_bytes()) +
                          " bytes, above the limit of " + std::to_string(limit));
  const auto total = checked_mul(info.volume_bytes(), steps);
  V4D_RETURN_ERROR_IF(!total, ErrorCode::kLimitExceeded, "data size overflows 64 bits");

  V4D_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> data, open_file_source(data_path));
  const uint64_t size = data->size();
  if (size != *total) {
    return Status(size < *total ? ErrorCode::kTruncated : ErrorCode::kCorrupt,
                  "'" + data_path.string() + "' is " + std::to_string(size) +
                      " bytes; the sidecar describes " + std::to_string(*total),
                  static_cast<int64_t>(std::min(size, *total)));
  }
  return std::unique_ptr<VolumeSequence>(
      new RawSequence(std::move(data), std::move(info), steps, std::move(data_path), options));
}

Status write_raw(VolumeSequence& sequence, const std::filesystem::path& sidecar_path) {
  const VolumeInfo& info = sequence.info();
  V4D_RETURN_IF_ERROR(info.validate());
  V4D_RETURN_ERROR_IF(sequence.step_count() == 0, ErrorCode::kInvalidArgument,
                      "cannot write an empty sequence");
  std::filesystem::path data_path = sidecar_path;
  data_path.replace_extension(".raw");
  V4D_RETURN_ERROR_IF(data_path == sidecar_path, ErrorCode::kInvalidArgument,
                      "the sidecar must not end in .raw: '" + sidecar_path.string() + "'");

  V4D_ASSIGN_OR_RETURN(AtomicFile data, AtomicFile::create(data_path));
  Volume step;
  for (uint32_t t = 0; t < sequence.step_count(); ++t) {
    V4D_RETURN_IF_ERROR(sequence.read_step(t, step));
    V4D_RETURN_IF_ERROR(data.write(step.bytes()));
  }

  json j;
  j["format"] = "v4d-raw";
  j["version"] = kSidecarVersion;
  j["data"] = data_path.filename().string();
  j["dims"] = {info.dims.x, info.dims.y, info.dims.z};
  j["steps"] = sequence.step_count();
  j["voxel_type"] = voxel_type_name(info.type);
  j["byte_order"] = "little";
  j["spacing"] = info.spacing;
  j["spatial_unit"] = spatial_unit_name(info.spatial_unit);
  j["voxel_to_world"] = info.voxel_to_world;
  j["time_step"] = info.time_step;
  j["time_unit"] = time_unit_name(info.time_unit);
  j["time_offset"] = info.time_offset;
  j["scale_slope"] = info.scale_slope;
  j["scale_intercept"] = info.scale_intercept;
  j["metadata"] = json::object();
  for (const auto& [k, v] : info.metadata) j["metadata"][k] = v;
  const std::string text = j.dump(2) + "\n";

  V4D_RETURN_IF_ERROR(data.commit());
  return write_file_atomically(
      sidecar_path, {reinterpret_cast<const uint8_t*>(text.data()), text.size()});
}

}  // namespace v4d
