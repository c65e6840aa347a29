// The conformance suite on disk: generating the vectors with their manifests, and checking a
// decoder against them.
//
//   DIR/index.json                  the vectors, positive and negative, by name
//   DIR/NAME.mvd|.dllo, NAME.json   a positive vector and its manifest (features, info, SHA-256 of
//                                   every decoded step, reference images with their tolerance)
//   DIR/images/NAME.K.png, .tf.json reference image K of a vector and its transfer function
//   DIR/negative/NAME.*, NAME.json  a negative vector and the error class it must produce
//   DIR/COVERAGE.md                 which vectors exercise each feature
#ifndef CONFORMANCE_SUITE_H_
#define CONFORMANCE_SUITE_H_

#include <filesystem>
#include <string>
#include <vector>

#include "conformance/decoder_under_test.h"
#include "v4d/status.h"

namespace conformance {

struct GenerateOptions {
  bool images = true;  // render the reference PNGs (the manifests list them either way)
};
v4d::Status generate_vectors(const std::filesystem::path& dir, const GenerateOptions& options = {});

struct CheckOptions {
  bool images = true;
  std::string only;  // a vector name; empty = all
};
struct CheckResult {
  std::string vector;
  bool negative = false;
  std::string check;  // "bytes", "info", "steps", "image 0", "rejects"
  bool pass = false;
  std::string detail;
  std::vector<std::string> features;
};
v4d::Result<std::vector<CheckResult>> check_vectors(const std::filesystem::path& dir, DecoderUnderTest& decoder,
                                                    const CheckOptions& options = {});
// A pass/fail table per vector and one per feature.
std::string format_report(const std::vector<CheckResult>& results);

}  // namespace conformance

#endif  // CONFORMANCE_SUITE_H_
