// Where an encoder's bytes go: appended in order, and now and then an earlier range overwritten
// (a header whose sizes are known only after what follows it). Encoders write to a sink; these
// helpers give the sink of an atomically written file and of a memory buffer.
#ifndef V4D_OUTPUT_SINK_H_
#define V4D_OUTPUT_SINK_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <vector>

#include "v4d/status.h"

namespace v4d {

struct OutputSink {
  std::function<Status(std::span<const uint8_t>)> append;
  std::function<Status(uint64_t offset, std::span<const uint8_t>)> overwrite;
};

using Producer = std::function<Status(const OutputSink&)>;

// Runs `produce` into `path`, written atomically (v4d/atomic_file.h): the file appears only if
// produce succeeds. Where `path` is a stream (standard output, a pipe), the output is assembled
// in memory and written once complete, so a failure writes nothing there either.
Status produce_file(const std::filesystem::path& path, const Producer& produce);
Result<std::vector<uint8_t>> produce_in_memory(const Producer& produce);

}  // namespace v4d

#endif  // V4D_OUTPUT_SINK_H_
