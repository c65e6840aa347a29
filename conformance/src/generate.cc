// Writes the vector set: the bytes of vectors.h, manifests computed from them with the reference
// decoder (lossless ones checked against their input), reference images, and the coverage table.
#include <algorithm>
#include <cstring>
#include <map>
#include <set>

#include "conformance/features.h"
#include "conformance/sha256.h"
#include "conformance/suite.h"
#include "render/transfer_function.h"
#include "v4d/atomic_file.h"
#include "v4d/image_io.h"
#include "v4d/volume.h"

namespace conformance {
namespace {

using v4d::ErrorCode;
using v4d::Status;
namespace fs = std::filesystem;

Status write_text(const fs::path& path, const std::string& text) {
  return v4d::write_file_atomically(path, {reinterpret_cast<const uint8_t*>(text.data()), text.size()});
}
Status write_json(const fs::path& path, const nlohmann::json& j) { return write_text(path, j.dump(2) + "\n"); }

// The range of values of decoded voxels (for the presets, which span the data's range).
template <class T>
std::array<double, 2> range_of(std::span<const uint8_t> bytes) {
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return {double(*lo), double(*hi)};
}
std::array<double, 2> value_range(std::span<const uint8_t> bytes, v4d::VoxelType type) {
  switch (type) {
    case v4d::VoxelType::kU8: return range_of<uint8_t>(bytes);
    case v4d::VoxelType::kU16: return range_of<uint16_t>(bytes);
    case v4d::VoxelType::kI16: return range_of<int16_t>(bytes);
    case v4d::VoxelType::kF32: return range_of<float>(bytes);
    case v4d::VoxelType::kI32: return range_of<int32_t>(bytes);
    case v4d::VoxelType::kU32: return range_of<uint32_t>(bytes);
    case v4d::VoxelType::kF64: return range_of<double>(bytes);
  }
  return {0, 1};
}

nlohmann::json image_json(const ImageCase& c, const std::string& png, const std::string& tf) {
  nlohmann::json j = {{"step", c.step},          {"image", png},
                      {"tf", tf},                {"tf_preset", c.tf},
                      {"width", c.width},        {"height", c.height},
                      {"azimuth", c.azimuth},    {"elevation", c.elevation},
                      {"mode", c.mip ? "mip" : "composite"},
                      // spec/rendering.md §7: the bounds a conforming renderer must meet.
                      {"max_e_t_per_1e5_pixels", 0.5}, {"max_pixel_error", 16}};
  j["projection"] = c.perspective_fov > 0 ? "perspective" : "orthographic";
  if (c.perspective_fov > 0) j["fov_degrees"] = c.perspective_fov;
  return j;
}

// Writes the vector and its manifest; `features_out` gets the features its bytes show.
Status generate_positive(const fs::path& dir, const PositiveVector& v, const GenerateOptions& options,
                         std::set<std::string>& features_out) {
  const std::string file = v.name + "." + v.format;
  const fs::path path = dir / file;
  V4D_RETURN_IF_ERROR(v4d::write_file_atomically(path, v.bytes));
  V4D_ASSIGN_OR_RETURN(std::set<std::string> features, scan_features(v.bytes));
  features_out = features;
  V4D_ASSIGN_OR_RETURN(nlohmann::json info, reference_info(path));
  nlohmann::json manifest = {{"name", v.name},
                             {"format", v.format},
                             {"file", file},
                             {"description", v.description},
                             {"file_size", v.bytes.size()},
                             {"file_sha256", sha256_hex(v.bytes)},
                             {"features", features},
                             {"info", info}};
  const uint32_t steps = info["steps"].get<uint32_t>();
  nlohmann::json step_list = nlohmann::json::array();
  std::vector<std::vector<uint8_t>> decoded;
  for (uint32_t t = 0; t < steps; ++t) {
    DecodeOutcome out = decode_step(v.bytes, t, true);
    if (!out.status.ok()) return out.status.with_context(v.name + " step " + std::to_string(t));
    const std::string digest = sha256_hex(out.voxels);
    if (!v.input_sha256.empty() && v.input_sha256.at(t) != digest) {
      return Status(ErrorCode::kInternal, v.name + ": lossless vector decodes step " + std::to_string(t) +
                                              " to other voxels than its input");
    }
    step_list.push_back({{"step", t}, {"sha256", digest}});
    decoded.push_back(std::move(out.voxels));
  }
  manifest["steps"] = step_list;
  if (!v.input_sha256.empty()) manifest["decoded_equals_input"] = true;

  nlohmann::json images = nlohmann::json::array();
  auto decoder = make_reference_decoder();
  const auto type = v4d::parse_voxel_type(info["voxel_type"].get<std::string>());
  if (!type.ok()) return type.status();
  for (size_t k = 0; k < v.images.size(); ++k) {
    const ImageCase& c = v.images[k];
    const std::string stem = "images/" + v.name + "." + std::to_string(k);
    const auto r = value_range(decoded.at(c.step), *type);
    V4D_ASSIGN_OR_RETURN(render::TransferFunction tf, render::preset_transfer_function(c.tf, r[0], r[1] > r[0] ? r[1] : r[0] + 1));
    V4D_RETURN_IF_ERROR(write_text(dir / (stem + ".tf.json"), render::to_json(tf)));
    if (options.images) {
      V4D_ASSIGN_OR_RETURN(v4d::ImageRgba8 picture, decoder->render(path, c, dir / (stem + ".tf.json")));
      V4D_RETURN_IF_ERROR(v4d::write_png(picture, dir / (stem + ".png")));
    }
    images.push_back(image_json(c, stem + ".png", stem + ".tf.json"));
  }
  manifest["images"] = images;
  return write_json(dir / (v.name + ".json"), manifest);
}

Status generate_negative(const fs::path& dir, const NegativeVector& v) {
  const std::string file = v.name + "." + v.format;
  V4D_RETURN_IF_ERROR(v4d::write_file_atomically(dir / "negative" / file, v.bytes));
  nlohmann::json m = {{"name", v.name},
                      {"format", v.format},
                      {"file", file},
                      {"description", v.description},
                      {"file_sha256", sha256_hex(v.bytes)},
                      {"strict", v.strict},
                      {"step", v.step},
                      {"expect", v4d::error_code_name(v.expect)}};
  if (!v.field.empty()) m["field"] = v.field;
  return write_json(dir / "negative" / (v.name + ".json"), m);
}

std::string coverage_table(const std::map<std::string, std::vector<std::string>>& by_feature) {
  std::string md =
      "# Feature coverage of the positive vectors\n\n"
      "Written by `v4d-conformance generate`; features as `conformance/src/features.cc` finds them in the bytes.\n\n"
      "| feature | required | vectors |\n| --- | --- | --- |\n";
  const auto& required = required_features();
  std::set<std::string> all(required.begin(), required.end());
  for (const auto& [f, _] : by_feature) all.insert(f);
  for (const std::string& f : all) {
    const bool is_required = std::find(required.begin(), required.end(), f) != required.end();
    std::string names;
    if (auto it = by_feature.find(f); it != by_feature.end()) {
      for (const std::string& n : it->second) names += (names.empty() ? "" : ", ") + n;
    }
    md += "| " + f + " | " + (is_required ? "yes" : "") + " | " + (names.empty() ? "**none**" : names) + " |\n";
  }
  return md;
}

}  // namespace

Status generate_vectors(const fs::path& dir, const GenerateOptions& options) {
  std::error_code ec;
  if (fs::exists(dir) && !fs::is_empty(dir, ec) && !fs::exists(dir / "index.json")) {
    return Status(ErrorCode::kInvalidArgument, dir.string() + " is neither empty nor a vector set: not touched");
  }
  for (const char* sub : {"images", "negative"}) fs::remove_all(dir / sub, ec);
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file()) fs::remove(entry.path(), ec);
  }
  fs::create_directories(dir / "images", ec);
  fs::create_directories(dir / "negative", ec);
  if (ec) return Status(ErrorCode::kIoError, "cannot create " + dir.string() + ": " + ec.message());

  nlohmann::json index = {{"suite", "v4d conformance vectors"}, {"positive", nlohmann::json::array()},
                          {"negative", nlohmann::json::array()}};
  V4D_RETURN_IF_ERROR(write_json(dir / "index.json", index));  // marks the folder as a vector set
  std::map<std::string, std::vector<std::string>> by_feature;
  for (const PositiveVector& v : positive_vectors()) {
    std::set<std::string> features;
    V4D_RETURN_IF_ERROR(generate_positive(dir, v, options, features));
    for (const std::string& f : features) by_feature[f].push_back(v.name);
    index["positive"].push_back(v.name);
  }
  for (const NegativeVector& v : negative_vectors()) {
    V4D_RETURN_IF_ERROR(generate_negative(dir, v));
    index["negative"].push_back(v.name);
  }
  V4D_RETURN_IF_ERROR(write_text(dir / "COVERAGE.md", coverage_table(by_feature)));
  for (const std::string& f : required_features()) {
    if (!by_feature.count(f)) {
      return Status(ErrorCode::kInternal, "no positive vector exercises the required feature '" + f + "'");
    }
  }
  return write_json(dir / "index.json", index);
}

}  // namespace conformance
