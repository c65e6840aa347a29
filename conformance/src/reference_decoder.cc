// The reference decoder under test: libmvd, libdllo and the reference ray-caster, in process.
#include <algorithm>

#include "conformance/decoder_under_test.h"
#include "dllo/reader.h"
#include "mvd/reader.h"
#include "render/brick_source.h"
#include "render/ray_caster.h"
#include "render/transfer_function.h"
#include "v4d/byte_source.h"

namespace conformance {
namespace {

using v4d::ErrorCode;
using v4d::Status;

enum class Format { kMvd, kDllo, kUnknown };

Format format_of(std::span<const uint8_t> head) {
  if (head.size() >= 4 && head[0] == 0x89 && head[1] == 'M' && head[2] == 'V' && head[3] == 'D') return Format::kMvd;
  if (head.size() >= 4 && head[0] == 0x89 && head[1] == 'D' && head[2] == 'L' && head[3] == 'O') return Format::kDllo;
  return Format::kUnknown;
}

template <class Reader, class Options>
DecodeOutcome decode_with(std::span<const uint8_t> file, uint32_t step, bool strict) {
  Options options;
  options.strict = strict;
  options.max_volume_bytes = 1u << 30;
  auto reader = Reader::open(v4d::make_memory_source(std::vector<uint8_t>(file.begin(), file.end())), options);
  if (!reader.ok()) return {reader.status(), {}};
  if (Status s = (*reader)->seek(step); !s.ok()) return {s, {}};
  if (auto frame = (*reader)->next(); !frame.ok()) return {frame.status(), {}};
  v4d::Volume volume;
  if (Status s = (*reader)->reconstruct(volume); !s.ok()) return {s, {}};
  const auto bytes = volume.bytes();
  return {Status(), std::vector<uint8_t>(bytes.begin(), bytes.end())};
}

nlohmann::json info_json(const char* format, const v4d::VolumeInfo& v, uint16_t minor, uint32_t steps,
                         v4d::ErrorMode mode, double bound, uint32_t gov_length, size_t govs) {
  nlohmann::json j;
  j["format"] = format;
  j["version"] = "1." + std::to_string(minor);
  j["dims"] = {v.dims.x, v.dims.y, v.dims.z};
  j["steps"] = steps;
  j["voxel_type"] = v4d::voxel_type_name(v.type);
  j["spacing"] = v.spacing;
  j["spatial_unit"] = v4d::spatial_unit_name(v.spatial_unit);
  j["voxel_to_world"] = v.voxel_to_world;
  j["time_step"] = v.time_step;
  j["time_unit"] = v4d::time_unit_name(v.time_unit);
  j["time_offset"] = v.time_offset;
  j["scale_slope"] = v.scale_slope;
  j["scale_intercept"] = v.scale_intercept;
  j["error_mode"] = v4d::error_mode_name(mode);
  j["error_bound"] = bound;
  j["gov_length"] = gov_length;
  j["gov_count"] = govs;
  j["metadata"] = v.metadata;
  return j;
}

class ReferenceDecoder final : public DecoderUnderTest {
 public:
  std::string name() const override { return "v4d (in process)"; }

  v4d::Result<nlohmann::json> info(const std::filesystem::path& file) override { return reference_info(file); }

  DecodeOutcome decode(const std::filesystem::path& file, uint32_t step, bool strict) override {
    auto bytes = read_file_bytes(file);
    if (!bytes.ok()) return {bytes.status(), {}};
    return decode_step(*bytes, step, strict);
  }

  v4d::Result<v4d::ImageRgba8> render(const std::filesystem::path& file, const ImageCase& image,
                                      const std::filesystem::path& tf_file) override {
    V4D_ASSIGN_OR_RETURN(auto source, render::open_brick_source(file));
    V4D_RETURN_IF_ERROR(source->seek(image.step));
    V4D_ASSIGN_OR_RETURN(const render::BrickFrame* frame, source->next());
    render::RenderSettings settings;
    settings.camera.width = image.width;
    settings.camera.height = image.height;
    settings.camera.azimuth = image.azimuth;
    settings.camera.elevation = image.elevation;
    if (image.perspective_fov > 0) {
      settings.camera.projection = render::Projection::kPerspective;
      settings.camera.fov_degrees = image.perspective_fov;
    }
    settings.mode = image.mip ? render::RenderMode::kMip : render::RenderMode::kComposite;
    V4D_ASSIGN_OR_RETURN(settings.tf, render::read_transfer_function(tf_file));
    render::RayCaster caster;
    V4D_ASSIGN_OR_RETURN(v4d::ImageRgbaF picture, caster.render(*frame, settings));
    return v4d::to_rgba8(picture);
  }
};

}  // namespace

DecodeOutcome decode_step(std::span<const uint8_t> file, uint32_t step, bool strict) {
  switch (format_of(file)) {
    case Format::kMvd: return decode_with<mvd::Reader, mvd::ReaderOptions>(file, step, strict);
    case Format::kDllo: return decode_with<dllo::Reader, dllo::ReaderOptions>(file, step, strict);
    case Format::kUnknown: break;
  }
  const bool short_file = file.size() < 8;
  return {Status(short_file ? ErrorCode::kTruncated : ErrorCode::kCorrupt, "not an MVD or DLLO file: bad magic",
                 0, "magic"),
          {}};
}

v4d::Result<std::vector<uint8_t>> read_file_bytes(const std::filesystem::path& path) {
  V4D_ASSIGN_OR_RETURN(auto source, v4d::open_file_source(path));
  std::vector<uint8_t> bytes(source->size());
  V4D_RETURN_IF_ERROR(source->read(0, bytes));
  return bytes;
}

v4d::Result<nlohmann::json> reference_info(const std::filesystem::path& file) {
  V4D_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file_bytes(file));
  const Format format = format_of(bytes);
  auto source = v4d::make_memory_source(std::move(bytes));
  switch (format) {
    case Format::kMvd: {
      V4D_ASSIGN_OR_RETURN(auto reader, mvd::Reader::open(std::move(source)));
      const mvd::FileInfo& i = reader->info();
      return info_json("mvd", i.volume, i.version_minor, i.step_count, i.error_mode, i.error_bound, i.gov_length,
                       i.govs.size());
    }
    case Format::kDllo: {
      V4D_ASSIGN_OR_RETURN(auto reader, dllo::Reader::open(std::move(source)));
      const dllo::FileInfo& i = reader->info();
      return info_json("dllo", i.volume, i.version_minor, i.step_count, i.error_mode, i.error_bound, i.gov_length,
                       i.govs.size());
    }
    case Format::kUnknown: break;
  }
  return Status(ErrorCode::kCorrupt, "not an MVD or DLLO file: bad magic", 0, "magic");
}

v4d::ErrorCode error_class_in(std::string_view message) {
  // The earliest "CLASS:" wins ("v4d decode: corrupt: 'truncated.mvd': ..." is corrupt).
  ErrorCode found = ErrorCode::kOk;
  size_t first = std::string_view::npos;
  for (int c = 1; c <= static_cast<int>(ErrorCode::kInternal); ++c) {
    const ErrorCode code = static_cast<ErrorCode>(c);
    const size_t at = message.find(std::string(v4d::error_code_name(code)) + ":");
    if (at < first) first = at, found = code;
  }
  return found;
}

std::unique_ptr<DecoderUnderTest> make_reference_decoder() { return std::make_unique<ReferenceDecoder>(); }

}  // namespace conformance
