// What the runner checks: a decoder (and renderer) of MVD and DLLO files. The reference one calls
// libmvd, libdllo and the reference ray-caster in process; a command decoder is any program that
// speaks the protocol of conformance/README.md:
//
//   DECODER info FILE --json                         the file's info as a JSON object on stdout
//   DECODER decode FILE --time T --raw OUT [--strict]  step T's voxels to OUT (x fastest, little-endian)
//   DECODER render FILE --time T --size WxH --azimuth A --elevation E [--perspective FOV]
//           [--mode mip] --tf TF.json --out OUT.png
//
// exiting 0 on success; on a rejected file non-zero, with the error class followed by a colon
// ("corrupt:", "truncated:", "checksum mismatch:", "unsupported:", "limit exceeded:", "not found:")
// in its message on stderr; the first class so named counts.
#ifndef CONFORMANCE_DECODER_UNDER_TEST_H_
#define CONFORMANCE_DECODER_UNDER_TEST_H_

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "conformance/vectors.h"
#include "v4d/image.h"
#include "v4d/status.h"

namespace conformance {

struct DecodeOutcome {
  v4d::Status status;           // ok: voxels holds the step
  std::vector<uint8_t> voxels;  // x fastest, little-endian, the file's voxel type
};

class DecoderUnderTest {
 public:
  virtual ~DecoderUnderTest() = default;
  virtual std::string name() const = 0;
  virtual v4d::Result<nlohmann::json> info(const std::filesystem::path& file) = 0;
  virtual DecodeOutcome decode(const std::filesystem::path& file, uint32_t step, bool strict) = 0;
  virtual v4d::Result<v4d::ImageRgba8> render(const std::filesystem::path& file, const ImageCase& image,
                                              const std::filesystem::path& tf_file) = 0;
};

std::unique_ptr<DecoderUnderTest> make_reference_decoder();
// `command`: the program (and leading arguments) to run; temporary files go to `work_dir`.
std::unique_ptr<DecoderUnderTest> make_command_decoder(std::string command, std::filesystem::path work_dir);

// A whole file's bytes.
v4d::Result<std::vector<uint8_t>> read_file_bytes(const std::filesystem::path& path);

// The reference decoder on bytes in memory: open (MVD or DLLO by magic), seek to `step`, decode.
DecodeOutcome decode_step(std::span<const uint8_t> file, uint32_t step, bool strict);

// The protocol's info object for an MVD or DLLO file (what `v4d info --json` prints, these keys).
v4d::Result<nlohmann::json> reference_info(const std::filesystem::path& file);

// The first error class named with a colon in a decoder's message ("checksum mismatch: ..."), or
// kOk if none is.
v4d::ErrorCode error_class_in(std::string_view message);

}  // namespace conformance

#endif  // CONFORMANCE_DECODER_UNDER_TEST_H_
