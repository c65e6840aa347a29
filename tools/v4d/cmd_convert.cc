#include <cstdio>

#include "args.h"
#include "command_io.h"
#include "commands.h"
#include "sequence_input.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {

int run_convert(int argc, char** argv) {
  constexpr const char* kName = "convert";
  auto args = Args::parse(argc, argv, {"--output"}, {"--allow-nonfinite", "--sync", "--force", "--quiet", "--verbose"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  auto files = split_inputs_and_output(*args, 1, "IN and OUT");
  if (!files.ok()) return usage_error(kName, files.status().message());
  const std::string& out = files->output;
  if (Status s = check_sequence_output(out); !s.ok()) return usage_error(kName, s.message());
  if (Status s = refuse_existing_output(out, *args); !s.ok()) return fail(kName, s);

  ReadOptions options;
  options.allow_non_finite = args->has("--allow-nonfinite");
  StdinSpool spool;
  auto in = spool.path_for(files->inputs[0]);
  if (!in.ok()) return fail(kName, in.status());
  auto source = open_input(*in, std::nullopt, options);
  spool.release();
  if (!source.ok()) return fail(kName, source.status());
  const Console console(*args, is_stdio(out));
  console.detail("input %s: %zu metadata entries\n", files->inputs[0].c_str(), (*source)->info().metadata.size());
  ProgressBar bar("converting", !console.quiet());
  if (Status s = write_sequence_output(**source, out, bar); !s.ok()) return fail(kName, s);
  console.info("wrote %s: %s x %u steps, %s\n", output_name(out),
               to_string((*source)->info().dims).c_str(), (*source)->step_count(),
               voxel_type_name((*source)->info().type));
  return kExitOk;
}

}  // namespace v4d::cli
