#include "v4d/output_sink.h"

#include <cstring>

#include "v4d/atomic_file.h"

namespace v4d {

Status produce_file(const std::filesystem::path& path, const Producer& produce) {
  V4D_ASSIGN_OR_RETURN(AtomicFile file, AtomicFile::create(path));
  if (file.is_stream()) {  // a pipe cannot take the header's late rewrite: assemble the file first
    V4D_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, produce_in_memory(produce));
    V4D_RETURN_IF_ERROR(file.write(bytes));
    return file.commit();
  }
  const OutputSink sink{[&](std::span<const uint8_t> b) { return file.write(b); },
                        [&](uint64_t offset, std::span<const uint8_t> b) { return file.write_at(offset, b); }};
  V4D_RETURN_IF_ERROR(produce(sink));
  return file.commit();
}

Result<std::vector<uint8_t>> produce_in_memory(const Producer& produce) {
  std::vector<uint8_t> out;
  const OutputSink sink{[&](std::span<const uint8_t> b) {
                          out.insert(out.end(), b.begin(), b.end());
                          return ok_status();
                        },
                        [&](uint64_t offset, std::span<const uint8_t> b) {
                          V4D_RETURN_ERROR_IF(offset > out.size() || b.size() > out.size() - offset,
                                              ErrorCode::kInternal, "overwrite past the end of the output");
                          std::memcpy(out.data() + offset, b.data(), b.size());
                          return ok_status();
                        }};
  V4D_RETURN_IF_ERROR(produce(sink));
  return out;
}

}  // namespace v4d
