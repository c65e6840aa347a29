// The v4d subcommands. Each takes the words after its name and returns the process exit code.
#ifndef V4D_TOOLS_COMMANDS_H_
#define V4D_TOOLS_COMMANDS_H_

#include <string>

#include "args.h"
#include "v4d/status.h"

namespace v4d::cli {

// Exit codes, the same for every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the input or the operation failed (message on stderr)
inline constexpr int kExitUsage = 2;    // the command line is wrong (message + usage on stderr)

struct Command {
  const char* name;
  const char* summary;  // one line for `v4d --help`
  const char* usage;    // full text for `v4d NAME --help`
  int (*run)(int argc, char** argv);
};

int run_phantom(int argc, char** argv);
int run_convert(int argc, char** argv);
int run_info(int argc, char** argv);
int run_metrics(int argc, char** argv);
int run_compare(int argc, char** argv);
int run_render(int argc, char** argv);
int run_demo(int argc, char** argv);
int run_encode(int argc, char** argv);
int run_decode(int argc, char** argv);
int run_verify(int argc, char** argv);

// Output files are written atomically (temporary name, rename) but, as gzip does, not fsynced
// unless the command line says --sync.
void apply_sync_flag(const Args& args);

// Prints "v4d NAME: <error>" to stderr and returns kExitFailure.
int fail(const char* command, const Status& status);
// Prints "v4d NAME: <message>" and the command's usage to stderr, returns kExitUsage.
int usage_error(const char* command, const std::string& message);
// Prints the command's usage to stdout and returns kExitOk.
int print_usage(const char* command);

}  // namespace v4d::cli

#endif  // V4D_TOOLS_COMMANDS_H_
