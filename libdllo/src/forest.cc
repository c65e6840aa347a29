#include "dllo/forest.h"

#include <algorithm>
#include <string>

namespace dllo {

using v4d::ErrorCode;

v4d::Result<Forest> Forest::make(v4d::Dims dims, uint8_t root_level, uint8_t min_leaf_level) {
  V4D_RETURN_ERROR_IF(dims.x < 1 || dims.y < 1 || dims.z < 1, ErrorCode::kInvalidArgument, "empty volume");
  V4D_RETURN_ERROR_IF(root_level > 10 || min_leaf_level > root_level, ErrorCode::kInvalidArgument,
                      "need min_leaf_level ≤ root_level ≤ 10, got " + std::to_string(min_leaf_level) + " and " +
                          std::to_string(root_level));
  Forest f;
  f.dims_ = dims;
  f.root_level_ = root_level;
  f.min_leaf_level_ = min_leaf_level;
  const uint32_t e = f.root_edge();
  f.grid_ = {(dims.x + e - 1) / e, (dims.y + e - 1) / e, (dims.z + e - 1) / e};
  return f;
}

v4d::Dims Forest::origin(const OctantKey& k) const {
  const uint32_t e = edge(k.depth);
  return {(k.root % grid_.x) * root_edge() + k.x * e, (k.root / grid_.x % grid_.y) * root_edge() + k.y * e,
          (k.root / (grid_.x * grid_.y)) * root_edge() + k.z * e};
}

bool Forest::contains(const OctantKey& k) const {
  if (k.root >= root_count() || k.depth > max_depth()) return false;
  const uint32_t n = 1u << k.depth;
  if (k.x >= n || k.y >= n || k.z >= n) return false;
  const v4d::Dims o = origin(k);
  return o.x < dims_.x && o.y < dims_.y && o.z < dims_.z;
}

Box Forest::box(const OctantKey& k) const {
  const uint32_t e = edge(k.depth);
  const v4d::Dims o = origin(k);
  return {o, {std::min(e, dims_.x - o.x), std::min(e, dims_.y - o.y), std::min(e, dims_.z - o.z)}};
}

uint64_t Forest::order(const OctantKey& k) const {
  const uint8_t shift = static_cast<uint8_t>(max_depth() - k.depth);
  const uint32_t x = k.x << shift, y = k.y << shift, z = k.z << shift;
  uint64_t code = 0;
  for (int bit = max_depth() - 1; bit >= 0; --bit) {
    code = (code << 3) | (uint64_t{(z >> bit) & 1u} << 2) | (uint64_t{(y >> bit) & 1u} << 1) | ((x >> bit) & 1u);
  }
  return (uint64_t{k.root} << 30) | code;
}

}  // namespace dllo
