// Checks a decoder against the vector set on disk: the manifests say what to expect.
#include <fstream>
#include <map>
#include <sstream>

#include "conformance/sha256.h"
#include "conformance/suite.h"
#include "v4d/image_io.h"
#include "v4d/metrics.h"

namespace conformance {
namespace {

using v4d::ErrorCode;
using v4d::Status;
namespace fs = std::filesystem;

v4d::Result<nlohmann::json> read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return Status(ErrorCode::kNotFound, "cannot open " + path.string());
  auto j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status(ErrorCode::kCorrupt, path.string() + ": not JSON");
  return j;
}

struct Results {
  std::vector<CheckResult> list;
  void add(const nlohmann::json& m, bool negative, std::string check, bool pass, std::string detail) {
    CheckResult r;
    r.vector = m.value("name", "?");
    r.negative = negative;
    r.check = std::move(check);
    r.pass = pass;
    r.detail = std::move(detail);
    if (m.contains("features")) r.features = m["features"].get<std::vector<std::string>>();
    list.push_back(std::move(r));
  }
};

void check_positive(const fs::path& dir, const nlohmann::json& m, DecoderUnderTest& decoder,
                    const CheckOptions& options, Results& results) {
  const fs::path file = dir / m["file"].get<std::string>();
  auto bytes = read_file_bytes(file);
  const bool intact = bytes.ok() && sha256_hex(*bytes) == m["file_sha256"].get<std::string>();
  results.add(m, false, "bytes", intact, intact ? "" : "the vector file differs from its manifest's SHA-256");

  auto info = decoder.info(file);
  if (!info.ok()) {
    results.add(m, false, "info", false, info.status().to_string());
  } else {
    std::string mismatch;
    for (const auto& [key, expected] : m["info"].items()) {
      if (!info->contains(key)) {
        mismatch += (mismatch.empty() ? "" : "; ") + key + " missing";
      } else if ((*info)[key] != expected) {
        mismatch += (mismatch.empty() ? "" : "; ") + key + " is " + (*info)[key].dump() + ", expected " + expected.dump();
      }
    }
    results.add(m, false, "info", mismatch.empty(), mismatch);
  }

  std::string failure;
  uint32_t decoded = 0;
  for (const auto& s : m["steps"]) {
    const uint32_t t = s["step"].get<uint32_t>();
    DecodeOutcome out = decoder.decode(file, t, true);
    if (!out.status.ok()) {
      failure = "step " + std::to_string(t) + ": " + out.status.to_string();
      break;
    }
    if (sha256_hex(out.voxels) != s["sha256"].get<std::string>()) {
      failure = "step " + std::to_string(t) + ": decoded voxels differ (SHA-256)";
      break;
    }
    ++decoded;
  }
  results.add(m, false, "steps", failure.empty(),
              failure.empty() ? std::to_string(decoded) + " steps bit-exact" : failure);

  if (!options.images) return;
  for (size_t k = 0; k < m["images"].size(); ++k) {
    const auto& c = m["images"][k];
    ImageCase image;
    image.step = c["step"].get<uint32_t>();
    image.width = c["width"].get<uint32_t>();
    image.height = c["height"].get<uint32_t>();
    image.azimuth = c["azimuth"].get<double>();
    image.elevation = c["elevation"].get<double>();
    image.perspective_fov = c.value("fov_degrees", 0.0);
    image.mip = c["mode"] == "mip";
    const std::string name = "image " + std::to_string(k);
    auto reference = v4d::read_png(dir / c["image"].get<std::string>());
    auto rendered = decoder.render(file, image, dir / c["tf"].get<std::string>());
    if (!reference.ok() || !rendered.ok()) {
      results.add(m, false, name, false, (!reference.ok() ? reference.status() : rendered.status()).to_string());
      continue;
    }
    auto error = v4d::image_error(*reference, *rendered);
    if (!error.ok()) {
      results.add(m, false, name, false, error.status().to_string());
      continue;
    }
    const double pixels = double(image.width) * image.height;
    const double e_t_per_1e5 = error->e_t * 1e5 / pixels;
    const bool pass = e_t_per_1e5 <= c["max_e_t_per_1e5_pixels"].get<double>() &&
                      error->max_pixel_error <= c["max_pixel_error"].get<double>();
    std::ostringstream d;
    d.precision(3);
    d << "E_A " << error->e_a << ", E_T " << error->e_t << " (" << e_t_per_1e5 << " per 1e5 px), max D "
      << error->max_pixel_error;
    results.add(m, false, name, pass, d.str());
  }
}

void check_negative(const fs::path& dir, const nlohmann::json& m, DecoderUnderTest& decoder, Results& results) {
  const fs::path file = dir / "negative" / m["file"].get<std::string>();
  const std::string expect = m["expect"].get<std::string>();
  DecodeOutcome out = decoder.decode(file, m["step"].get<uint32_t>(), m["strict"].get<bool>());
  if (out.status.ok()) {
    results.add(m, true, "rejects", false, "accepted; expected " + expect);
    return;
  }
  const std::string got = v4d::error_code_name(out.status.code());
  std::string detail = out.status.to_string();
  if (got != expect) detail = "expected " + expect + ", got " + detail;
  results.add(m, true, "rejects", got == expect, detail);
}

}  // namespace

v4d::Result<std::vector<CheckResult>> check_vectors(const fs::path& dir, DecoderUnderTest& decoder,
                                                    const CheckOptions& options) {
  V4D_ASSIGN_OR_RETURN(nlohmann::json index, read_json(dir / "index.json"));
  Results results;
  for (const auto& name : index["positive"]) {
    if (!options.only.empty() && name != options.only) continue;
    V4D_ASSIGN_OR_RETURN(nlohmann::json m, read_json(dir / (name.get<std::string>() + ".json")));
    check_positive(dir, m, decoder, options, results);
  }
  for (const auto& name : index["negative"]) {
    if (!options.only.empty() && name != options.only) continue;
    V4D_ASSIGN_OR_RETURN(nlohmann::json m, read_json(dir / "negative" / (name.get<std::string>() + ".json")));
    check_negative(dir, m, decoder, results);
  }
  if (results.list.empty()) return Status(ErrorCode::kNotFound, "no vector matched");
  return std::move(results.list);
}

std::string format_report(const std::vector<CheckResult>& results) {
  std::ostringstream out;
  out << "| vector | check | result | detail |\n| --- | --- | --- | --- |\n";
  std::map<std::string, std::pair<int, int>> by_feature;  // passed, failed
  std::map<std::string, bool> vector_pass;
  for (const CheckResult& r : results) {
    out << "| " << (r.negative ? "negative/" : "") << r.vector << " | " << r.check << " | "
        << (r.pass ? "pass" : "**FAIL**") << " | " << r.detail << " |\n";
    auto [it, _] = vector_pass.emplace(r.vector, true);
    it->second = it->second && r.pass;
  }
  for (const CheckResult& r : results) {
    if (r.check != "steps") continue;
    for (const std::string& f : r.features) {
      (vector_pass[r.vector] ? by_feature[f].first : by_feature[f].second)++;
    }
  }
  if (!by_feature.empty()) {
    out << "\n| feature | vectors passed | failed |\n| --- | --- | --- |\n";
    for (const auto& [f, counts] : by_feature) {
      out << "| " << f << " | " << counts.first << " | " << (counts.second ? "**" + std::to_string(counts.second) + "**" : "0")
          << " |\n";
    }
  }
  int failed = 0;
  for (const CheckResult& r : results) failed += r.pass ? 0 : 1;
  out << "\n" << results.size() - failed << " of " << results.size() << " checks passed";
  int vectors_failed = 0;
  for (const auto& [_, pass] : vector_pass) vectors_failed += pass ? 0 : 1;
  out << ", " << vector_pass.size() - vectors_failed << " of " << vector_pass.size() << " vectors\n";
  return out.str();
}

}  // namespace conformance
