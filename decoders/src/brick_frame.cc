#include "render/brick_frame.h"

#include <algorithm>

namespace render {

std::vector<float> brick_voxels_with_apron(const BrickFrame& frame, const VoxelBox& box, uint32_t apron) {
  const v4d::Volume& volume = *frame.volume;
  const v4d::Dims d = volume.dims();
  const uint64_t ex = uint64_t{box.extent.x} + 2 * apron, ey = uint64_t{box.extent.y} + 2 * apron,
                 ez = uint64_t{box.extent.z} + 2 * apron;
  std::vector<float> out(ex * ey * ez);
  auto clamp = [](int64_t v, uint32_t n) { return static_cast<uint32_t>(std::clamp<int64_t>(v, 0, int64_t{n} - 1)); };
  v4d::visit_voxel_type(volume.type(), [&](auto tag) {
    using T = decltype(tag);
    const auto v = volume.voxels<T>();
    size_t i = 0;
    for (uint64_t z = 0; z < ez; ++z) {
      const uint32_t sz = clamp(int64_t{box.origin.z} + int64_t(z) - apron, d.z);
      for (uint64_t y = 0; y < ey; ++y) {
        const uint32_t sy = clamp(int64_t{box.origin.y} + int64_t(y) - apron, d.y);
        for (uint64_t x = 0; x < ex; ++x) {
          const uint32_t sx = clamp(int64_t{box.origin.x} + int64_t(x) - apron, d.x);
          out[i++] = static_cast<float>(v[volume.index(sx, sy, sz)]);
        }
      }
    }
  });
  return out;
}

}  // namespace render
