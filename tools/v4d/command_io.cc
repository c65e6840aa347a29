#include "command_io.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "commands.h"
#include "v4d/nifti_io.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {
namespace {

// A stream whose name says no format (standard output, /dev/null) takes a NIfTI-1 stream.
bool takes_nifti_stream(const std::string& out) {
  return !sequence_file_format(out).ok() && is_stream_destination(out);
}

}  // namespace

Result<InputsAndOutput> split_inputs_and_output(const Args& args, size_t inputs, const std::string& what) {
  InputsAndOutput out;
  out.inputs = args.positional();
  if (auto o = args.value("--output")) {
    V4D_RETURN_ERROR_IF(out.inputs.size() != inputs, ErrorCode::kInvalidArgument,
                        "expected " + what + " (the output given by -o)");
    out.output = *o;
    return out;
  }
  V4D_RETURN_ERROR_IF(out.inputs.size() != inputs + 1, ErrorCode::kInvalidArgument, "expected " + what);
  out.output = out.inputs.back();
  out.inputs.pop_back();
  return out;
}

std::vector<std::string> files_written_for(const std::string& out) {
  if (!out.ends_with(".json")) return {out};
  return {out, std::filesystem::path(out).replace_extension(".raw").string()};
}

Status refuse_existing_output(const std::string& path, const Args& args) {
  if (args.has("--force") || is_stream_destination(path)) return ok_status();
  for (const std::string& file : files_written_for(path)) {
    struct stat st {};
    if (::stat(file.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;  // streams are written
    return Status(ErrorCode::kIoError, "'" + file + "' exists: left untouched (-f / --force overwrites it)");
  }
  return ok_status();
}

Status write_sequence_output(VolumeSequence& sequence, const std::string& out, ProgressBar& bar) {
  ProgressSequence shown(sequence, bar);
  return takes_nifti_stream(out) ? write_nifti(shown, out) : write_sequence(shown, out);
}

Status check_sequence_output(const std::string& out) {
  return takes_nifti_stream(out) ? ok_status() : sequence_file_format(out).status();
}

Console::Console(const Args& args, bool data_on_stdout)
    : quiet_(args.has("--quiet")), verbose_(args.has("--verbose") && !quiet_),
      stream_(data_on_stdout ? stderr : stdout) {}

void Console::info(const char* format, ...) const {
  va_list list;
  va_start(list, format);
  if (!quiet_) std::vfprintf(stream_, format, list);
  va_end(list);
}

void Console::detail(const char* format, ...) const {
  va_list list;
  va_start(list, format);
  if (verbose_) std::vfprintf(stream_, format, list);
  va_end(list);
}

namespace {

// What the first bytes of a stream say it is, as a file name's ending.
const char* suffix_for(std::span<const uint8_t> head) {
  auto starts = [&](std::initializer_list<uint8_t> magic) {
    return head.size() >= magic.size() && std::equal(magic.begin(), magic.end(), head.begin());
  };
  if (starts({0x1f, 0x8b})) return ".nii.gz";
  if (starts({0x89, 'M', 'V', 'D'})) return ".mvd";
  if (starts({0x89, 'D', 'L', 'O'})) return ".dllo";
  return ".nii";
}

// Reads up to out.size() bytes of standard input; fewer only at its end.
Result<size_t> read_stdin(std::span<uint8_t> out) {
  size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::read(STDIN_FILENO, out.data() + done, out.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Status(ErrorCode::kIoError, std::string("cannot read standard input: ") + std::strerror(errno));
    if (n == 0) break;
    done += static_cast<size_t>(n);
  }
  return done;
}

}  // namespace

Result<std::string> StdinSpool::path_for(const std::string& input) {
  if (!is_stdio(input)) return input;
  V4D_RETURN_ERROR_IF(::isatty(STDIN_FILENO), ErrorCode::kInvalidArgument,
                      "standard input is a terminal: pipe a file into it, or name the file");
  std::vector<uint8_t> buffer(size_t{1} << 20);
  V4D_ASSIGN_OR_RETURN(size_t got, read_stdin(std::span(buffer).first(8)));
  V4D_RETURN_ERROR_IF(got == 0, ErrorCode::kTruncated, "standard input is empty", 0);
  std::error_code ec;
  std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
  if (ec) dir = "/tmp";
  const auto name = dir / ("v4d-stdin-" + std::to_string(::getpid()) + suffix_for(std::span(buffer).first(got)));
  V4D_ASSIGN_OR_RETURN(AtomicFile file, AtomicFile::create(name));
  V4D_RETURN_ERROR_IF(file.is_stream(), ErrorCode::kIoError, "'" + name.string() + "' is not a file: cannot spool to it");
  while (got > 0) {
    V4D_RETURN_IF_ERROR(file.write(std::span(buffer).first(got)).with_context("copying standard input"));
    V4D_ASSIGN_OR_RETURN(got, read_stdin(buffer));
  }
  file_.emplace(std::move(file));
  return file_->temp_path().string();
}

Result<StepSpan> parse_step_span(const Args& args, uint32_t steps) {
  StepSpan span{0, steps};
  const auto time = args.value("--time");
  const auto range = args.value("--range");
  V4D_RETURN_ERROR_IF(time && range, ErrorCode::kInvalidArgument, "choose --time or --range");
  const std::string last = steps == 0 ? "none" : "0.." + std::to_string(steps - 1);
  if (time) {
    V4D_ASSIGN_OR_RETURN(uint64_t t, parse_uint(*time, "--time"));
    V4D_RETURN_ERROR_IF(t >= steps, ErrorCode::kNotFound, "--time " + *time + ": the file has steps " + last);
    return StepSpan{static_cast<uint32_t>(t), 1};
  }
  if (!range) return span;
  const auto colon = range->find(':');
  V4D_RETURN_ERROR_IF(colon == std::string::npos, ErrorCode::kInvalidArgument, "--range takes A:B (steps A..B-1)");
  uint64_t a = 0, b = steps;
  if (colon > 0) {
    V4D_ASSIGN_OR_RETURN(a, parse_uint(range->substr(0, colon), "--range"));
  }
  if (colon + 1 < range->size()) {
    V4D_ASSIGN_OR_RETURN(b, parse_uint(range->substr(colon + 1), "--range"));
  }
  V4D_RETURN_ERROR_IF(a >= b, ErrorCode::kInvalidArgument, "--range " + *range + ": need A < B");
  V4D_RETURN_ERROR_IF(b > steps, ErrorCode::kNotFound, "--range " + *range + ": the file has steps " + last);
  return StepSpan{static_cast<uint32_t>(a), static_cast<uint32_t>(b - a)};
}

int step_span_error(const char* command, const Status& status) {
  return status.code() == ErrorCode::kInvalidArgument ? usage_error(command, status.message()) : fail(command, status);
}

}  // namespace v4d::cli
