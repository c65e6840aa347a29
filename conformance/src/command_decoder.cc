// A decoder under test reached through the command protocol (decoder_under_test.h), one process
// per question, with its stdout and stderr captured in files of the work folder.
#include <sys/wait.h>

#include <cstdlib>
#include <sstream>

#include "conformance/decoder_under_test.h"
#include "v4d/image_io.h"

namespace conformance {
namespace {

using v4d::ErrorCode;
using v4d::Status;

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// A file the command wrote, as text (empty if it wrote none).
std::string slurp(const std::filesystem::path& path) {
  auto bytes = read_file_bytes(path);
  return bytes.ok() ? std::string(bytes->begin(), bytes->end()) : std::string();
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

class CommandDecoder final : public DecoderUnderTest {
 public:
  CommandDecoder(std::string command, std::filesystem::path work) : command_(std::move(command)), work_(std::move(work)) {
    std::filesystem::create_directories(work_);
  }
  std::string name() const override { return command_; }

  v4d::Result<nlohmann::json> info(const std::filesystem::path& file) override {
    auto run_status = run({"info", file.string(), "--json"});
    if (!run_status.ok()) return run_status;
    auto j = nlohmann::json::parse(slurp(out_), nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) {
      return Status(ErrorCode::kCorrupt, "`info --json` did not print a JSON object");
    }
    return j;
  }

  DecodeOutcome decode(const std::filesystem::path& file, uint32_t step, bool strict) override {
    const auto raw = work_ / "decoded.raw";
    std::filesystem::remove(raw);
    std::vector<std::string> args = {"decode", file.string(), "--time", std::to_string(step), "--raw", raw.string()};
    if (strict) args.push_back("--strict");
    Status s = run(args);
    if (!s.ok()) return {s, {}};
    const std::string bytes = slurp(raw);
    return {Status(), std::vector<uint8_t>(bytes.begin(), bytes.end())};
  }

  v4d::Result<v4d::ImageRgba8> render(const std::filesystem::path& file, const ImageCase& image,
                                      const std::filesystem::path& tf_file) override {
    const auto png = work_ / "rendered.png";
    std::filesystem::remove(png);
    std::vector<std::string> args = {"render", file.string(), "--time", std::to_string(image.step), "--size",
                                     std::to_string(image.width) + "x" + std::to_string(image.height), "--azimuth",
                                     number(image.azimuth), "--elevation", number(image.elevation), "--tf",
                                     tf_file.string(), "--out", png.string()};
    if (image.perspective_fov > 0) args.insert(args.end(), {"--perspective", number(image.perspective_fov)});
    if (image.mip) args.insert(args.end(), {"--mode", "mip"});
    V4D_RETURN_IF_ERROR(run(args));
    return v4d::read_png(png);
  }

 private:
  // Runs the command; a non-zero exit becomes a Status of the class its stderr names.
  Status run(const std::vector<std::string>& args) {
    std::string line = command_;
    for (const std::string& a : args) line += " " + quoted(a);
    line += " >" + quoted(out_.string()) + " 2>" + quoted(err_.string()) + " </dev/null";
    const int rc = std::system(line.c_str());
    if (rc == 0) return Status();
    std::string message = slurp(err_);
    while (!message.empty() && (message.back() == '\n' || message.back() == '\r')) message.pop_back();
    const int exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    if (!WIFEXITED(rc)) message = "killed by a signal (" + std::to_string(WTERMSIG(rc)) + "); " + message;
    const ErrorCode code = error_class_in(message);
    return Status(code == ErrorCode::kOk ? ErrorCode::kInternal : code,
                  "exit " + std::to_string(exit_code) + ": " + message);
  }

  std::string command_;
  std::filesystem::path work_;
  std::filesystem::path out_ = work_ / "stdout.txt", err_ = work_ / "stderr.txt";
};

}  // namespace

std::unique_ptr<DecoderUnderTest> make_command_decoder(std::string command, std::filesystem::path work_dir) {
  return std::make_unique<CommandDecoder>(std::move(command), std::move(work_dir));
}

}  // namespace conformance
