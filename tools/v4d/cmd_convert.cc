#include <cstdio>

#include "args.h"
#include "commands.h"
#include "sequence_input.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {

int run_convert(int argc, char** argv) {
  constexpr const char* kName = "convert";
  auto args = Args::parse(argc, argv, {}, {"--allow-nonfinite", "--sync"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  if (args->positional().size() != 2) return usage_error(kName, "expected IN and OUT");
  const std::string& in = args->positional()[0];
  const std::string& out = args->positional()[1];
  if (auto f = sequence_file_format(out); !f.ok()) return usage_error(kName, f.status().message());

  ReadOptions options;
  options.allow_non_finite = args->has("--allow-nonfinite");
  auto source = open_input(in, std::nullopt, options);
  if (!source.ok()) return fail(kName, source.status());
  if (Status s = write_sequence(**source, out); !s.ok()) return fail(kName, s);
  std::printf("wrote %s: %s x %u steps, %s\n", out.c_str(),
              to_string((*source)->info().dims).c_str(), (*source)->step_count(),
              voxel_type_name((*source)->info().type));
  return kExitOk;
}

}  // namespace v4d::cli
