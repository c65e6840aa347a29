// libFuzzer target for the MVD reader: opens the input as a file (strict or not, by the last
// byte), decodes every step it can, reconstructs, and seeks. Allocation is capped through
// ReaderOptions so a hostile header is an error, never an out-of-memory kill.
#include <cstdint>
#include <vector>

#include "mvd/reader.h"
#include "v4d/byte_source.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  mvd::ReaderOptions options;
  options.max_volume_bytes = 16u << 20;
  options.strict = (data[size - 1] & 1) != 0;
  auto reader = mvd::Reader::open(v4d::make_memory_source(std::vector<uint8_t>(data, data + size)), options);
  if (!reader.ok()) return 0;
  v4d::Volume volume;
  for (int i = 0; i < 64; ++i) {
    auto frame = (*reader)->next();
    if (!frame.ok()) break;
    (void)(*reader)->reconstruct(volume);
    for (uint32_t e : (*frame)->table) {
      if (e != mvd::kEmptyBlock) (void)(*reader)->keyblock(e);
    }
  }
  const uint32_t steps = (*reader)->info().step_count;
  if (steps > 0) {
    (void)(*reader)->seek(static_cast<uint32_t>(size % steps));
    if ((*reader)->next().ok()) (void)(*reader)->reconstruct(volume);
  }
  return 0;
}
