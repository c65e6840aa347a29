// What every v4d command does alike with its files and its messages, as gzip, zstd and xz do:
// "-" for standard input and output, -o FILE, -f (overwrite), -q (errors only), -v (details),
// and the steps a command works on (--time T, --range A:B).
#ifndef V4D_TOOLS_COMMAND_IO_H_
#define V4D_TOOLS_COMMAND_IO_H_

#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "args.h"
#include "progress_bar.h"
#include "v4d/atomic_file.h"
#include "v4d/status.h"
#include "v4d/volume_sequence.h"

namespace v4d::cli {

// "-": standard input as an input, standard output as an output.
inline bool is_stdio(const std::string& path) { return path == "-"; }
// How messages name an output: "standard output" for "-", else the path.
inline const char* output_name(const std::string& path) { return is_stdio(path) ? "standard output" : path.c_str(); }

// A command's inputs and its output: the output from -o / --output, or else the last positional.
struct InputsAndOutput {
  std::vector<std::string> inputs;
  std::string output;
};
// kInvalidArgument (a usage error) unless there are `inputs` inputs and one output.
Result<InputsAndOutput> split_inputs_and_output(const Args& args, size_t inputs, const std::string& what);

// An existing output is left untouched unless the command line says -f / --force: kIoError
// naming it (each of files_written_for). Streams ("-", devices, FIFOs) are never refused.
Status refuse_existing_output(const std::string& path, const Args& args);

// The files a sequence output writes: OUT, and beside a .json sidecar its .raw data.
std::vector<std::string> files_written_for(const std::string& out);

// Writes `sequence` to OUT: NIfTI or raw + JSON by its name, a NIfTI-1 (.nii) stream for "-";
// `bar` moves as steps are written.
Status write_sequence_output(VolumeSequence& sequence, const std::string& out, ProgressBar& bar);
// kInvalidArgument (a usage error) unless OUT names a sequence format or is "-".
Status check_sequence_output(const std::string& out);

// Messages: nothing but errors with -q / --quiet, details with -v / --verbose; on stderr when
// standard output carries the data.
class Console {
 public:
  explicit Console(const Args& args, bool data_on_stdout = false);
  bool quiet() const { return quiet_; }
  bool verbose() const { return verbose_; }
  void info(const char* format, ...) const __attribute__((format(printf, 2, 3)));
  void detail(const char* format, ...) const __attribute__((format(printf, 2, 3)));

 private:
  bool quiet_, verbose_;
  std::FILE* stream_;
};

// Standard input copied into a temporary file (the readers seek, and libnifti opens by name),
// named for what its first bytes are: .nii.gz (gzip), .mvd, .dllo, else .nii. The file is
// removed by release() (call it once the input is open: readers keep their descriptor), by the
// destructor, or by a signal (v4d::remove_temporaries_on_signals).
class StdinSpool {
 public:
  // `input` itself unless it is "-".
  Result<std::string> path_for(const std::string& input);
  void release() { file_.reset(); }

 private:
  std::optional<AtomicFile> file_;
};

// The steps a command works on: --time T (one step), --range A:B (steps A..B-1; A defaults to
// 0 and B to the step count), or else every step. kInvalidArgument for a malformed option (a
// usage error), kNotFound for steps the file does not have.
struct StepSpan {
  uint32_t first = 0, count = 0;
};
Result<StepSpan> parse_step_span(const Args& args, uint32_t steps);
// The exit for a parse_step_span error: usage (2) for a malformed option, failure (1) otherwise.
int step_span_error(const char* command, const Status& status);

}  // namespace v4d::cli

#endif  // V4D_TOOLS_COMMAND_IO_H_
