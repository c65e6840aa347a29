// libFuzzer target for the DLLO reader: opens the input as a file (strict or not, by the last
// byte), decodes every step it can, reconstructs, orders the leaves for a view, and seeks.
// Allocation is capped through ReaderOptions so a hostile header is an error, never an
// out-of-memory kill.
#include <cstdint>
#include <vector>

#include "dllo/reader.h"
#include "dllo/traversal.h"
#include "v4d/byte_source.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  dllo::ReaderOptions options;
  options.max_volume_bytes = 1u << 20;
  options.strict = (data[size - 1] & 1) != 0;
  auto reader = dllo::Reader::open(v4d::make_memory_source(std::vector<uint8_t>(data, data + size)), options);
  if (!reader.ok()) return 0;
  v4d::Volume volume;
  dllo::View view;
  view.perspective = (data[0] & 1) != 0;
  view.eye = {-3.5, 7, 2};
  view.direction = {0.3, -1, 0.2};
  for (int i = 0; i < 64; ++i) {
    auto frame = (*reader)->next();
    if (!frame.ok()) break;
    (void)(*reader)->reconstruct(volume);
    (void)dllo::front_to_back((*reader)->forest(), (*reader)->leaves(), view);
  }
  const uint32_t steps = (*reader)->info().step_count;
  if (steps > 0) {
    (void)(*reader)->seek(static_cast<uint32_t>(size % steps));
    if ((*reader)->next().ok()) (void)(*reader)->reconstruct(volume);
  }
  return 0;
}
