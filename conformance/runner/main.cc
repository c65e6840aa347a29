// v4d-conformance: generates the conformance vectors, and checks a decoder against them.
//
//   v4d-conformance generate DIR [--no-images]
//   v4d-conformance check [DIR] [--decoder CMD] [--only NAME] [--no-images] [--work DIR]
//
// `check` tests the reference libraries in process, or with --decoder any program that speaks
// the command protocol (conformance/README.md), and prints a pass/fail table per vector and per
// feature. Exit status: 0 all passed, 1 a check failed, 2 bad command line.
#include <cstdio>
#include <cstring>
#include <string>
#include <unistd.h>

#include "conformance/suite.h"

namespace {

int usage(const char* why) {
  if (why) std::fprintf(stderr, "v4d-conformance: %s\n", why);
  std::fprintf(stderr,
               "usage: v4d-conformance generate DIR [--no-images]\n"
               "       v4d-conformance check [DIR] [--decoder CMD] [--only NAME] [--no-images] [--work DIR]\n"
               "  DIR        the vector set (default: %s)\n"
               "  --decoder  a program speaking the command protocol (conformance/README.md);\n"
               "             default: the v4d libraries in process\n"
               "  --only     one vector, by name\n"
               "  --work     folder for the decoder's temporary files (default: a fresh one in /tmp)\n",
               V4D_CONFORMANCE_VECTORS);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage(nullptr);
  const std::string command = argv[1];
  std::string dir, decoder_command, only, work;
  bool images = true;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    if (a == "--no-images") {
      images = false;
    } else if (a == "--decoder") {
      if (!value(decoder_command)) return usage("--decoder needs a command");
    } else if (a == "--only") {
      if (!value(only)) return usage("--only needs a name");
    } else if (a == "--work") {
      if (!value(work)) return usage("--work needs a folder");
    } else if (a == "--help" || a == "-h") {
      usage(nullptr);
      return 0;
    } else if (a.starts_with("--") || !dir.empty()) {
      return usage(("unexpected argument " + a).c_str());
    } else {
      dir = a;
    }
  }
  if (command == "generate") {
    if (dir.empty()) return usage("generate needs DIR");
    conformance::GenerateOptions options;
    options.images = images;
    if (v4d::Status s = conformance::generate_vectors(dir, options); !s.ok()) {
      std::fprintf(stderr, "v4d-conformance generate: %s\n", s.to_string().c_str());
      return 1;
    }
    std::printf("wrote the vector set to %s\n", dir.c_str());
    return 0;
  }
  if (command != "check") return usage(("unknown command " + command).c_str());
  if (dir.empty()) dir = V4D_CONFORMANCE_VECTORS;
  if (work.empty()) work = std::filesystem::temp_directory_path() / ("v4d-conformance-" + std::to_string(::getpid()));
  auto decoder = decoder_command.empty() ? conformance::make_reference_decoder()
                                         : conformance::make_command_decoder(decoder_command, work);
  conformance::CheckOptions options;
  options.images = images;
  options.only = only;
  auto results = conformance::check_vectors(dir, *decoder, options);
  if (!decoder_command.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(work, ec);
  }
  if (!results.ok()) {
    std::fprintf(stderr, "v4d-conformance check: %s\n", results.status().to_string().c_str());
    return 1;
  }
  std::printf("decoder: %s\n\n%s", decoder->name().c_str(), conformance::format_report(*results).c_str());
  for (const auto& r : *results) {
    if (!r.pass) return 1;
  }
  return 0;
}
