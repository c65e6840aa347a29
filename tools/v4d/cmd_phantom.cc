#include <cstdio>

#include "args.h"
#include "command_io.h"
#include "commands.h"
#include "v4d/phantom.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {

int run_phantom(int argc, char** argv) {
  constexpr const char* kName = "phantom";
  auto args = Args::parse(argc, argv, {"--size", "--type", "--seed", "--noise", "--period", "--output"},
                          {"--sync", "--force", "--quiet", "--verbose"});
  if (!args.ok()) return usage_error(kName, args.status().message());
  if (args->wants_help()) return print_usage(kName);
  apply_sync_flag(*args);
  auto files = split_inputs_and_output(*args, 1, "NAME and OUT");
  if (!files.ok()) return usage_error(kName, files.status().message());
  const std::string& out = files->output;
  if (Status s = check_sequence_output(out); !s.ok()) return usage_error(kName, s.message());

  PhantomOptions options;
  auto kind = parse_phantom_kind(files->inputs[0]);
  if (!kind.ok()) return usage_error(kName, kind.status().message());
  options.kind = *kind;
  if (auto size = args->value("--size")) {
    auto list = parse_uint_list(*size, "--size");
    if (!list.ok()) return usage_error(kName, list.status().message());
    if (list->size() != 4) return usage_error(kName, "--size takes X,Y,Z,T");
    options.dims = Dims{(*list)[0], (*list)[1], (*list)[2]};
    options.steps = (*list)[3];
  }
  if (auto type = args->value("--type")) {
    auto t = parse_voxel_type(*type);
    if (!t.ok()) return usage_error(kName, t.status().message());
    options.type = *t;
  }
  if (auto seed = args->value("--seed")) {
    auto s = parse_uint(*seed, "--seed");
    if (!s.ok()) return usage_error(kName, s.status().message());
    options.seed = *s;
  }
  if (auto noise = args->value("--noise")) {
    auto n = parse_double(*noise, "--noise");
    if (!n.ok() || *n < 0) return usage_error(kName, "--noise takes a sigma ≥ 0");
    options.noise = *n;
  }
  if (auto period = args->value("--period")) {
    auto p = parse_uint(*period, "--period");
    if (!p.ok() || *p == 0 || *p > UINT32_MAX) return usage_error(kName, "--period takes a step count ≥ 1");
    options.period_steps = static_cast<uint32_t>(*p);
  }

  if (Status s = refuse_existing_output(out, *args); !s.ok()) return fail(kName, s);
  auto phantom = make_phantom(options);
  if (!phantom.ok()) return fail(kName, phantom.status());
  const Console console(*args, is_stdio(out));
  ProgressBar bar("writing", !console.quiet());
  if (Status s = write_sequence_output(**phantom, out, bar); !s.ok()) return fail(kName, s);
  const VolumeInfo& info = (*phantom)->info();
  console.info("wrote %s: %s phantom, %s x %u steps, %s, seed %llu\n", output_name(out),
              phantom_kind_name(options.kind), to_string(info.dims).c_str(), options.steps,
              voxel_type_name(info.type), static_cast<unsigned long long>(options.seed));
  return kExitOk;
}

}  // namespace v4d::cli
