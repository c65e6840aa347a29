// Multimodality fusion (thesis appendix B): two registered volumes of one geometry sampled at the
// same points, each classified and shaded with its own transfer function, mixed per sample with
// integration factors that depend on each volume's value, then composited as one volume.
#ifndef RENDER_SRC_FUSED_MARCH_H_
#define RENDER_SRC_FUSED_MARCH_H_

#include "ray_march.h"

namespace render::internal {

class FusedMarcher {
 public:
  // Both contexts carry gradient volumes (values are read from them, whatever the voxel type);
  // weights: tables whose raw opacity is α(v1), β(v2).
  FusedMarcher(const MarchContext& first, const MarchContext& second, const TfTable& first_weight, const TfTable& second_weight)
      : a_(first), b_(second), wa_(first_weight), wb_(second_weight) {}

  // spec/rendering.md §5, Fusion: α = w1·α1 + w2·α2, premultiplied colour w1·α1·S1 + w2·α2·S2,
  // with w1 = α(v1), w2 = β(v2) scaled down to w1 + w2 = 1 where they sum above 1.
  bool composite(const RayGeometry::Ray& ray, int32_t n0, int32_t n1, Partial& acc, float ert, MarchCounters& count) const {
    const auto& cls_a = *a_.context().cell_class;
    const auto& cls_b = *b_.context().cell_class;
    int32_t n = n0;
    while (n <= n1) {
      int32_t o[3];
      const uint64_t cell = a_.cell_of(ray, n, o);
      const int32_t end = a_.cell_run_end(ray, n, o, n1);
      if (cls_a[cell] == kTransparentCell && cls_b[cell] == kTransparentCell) {
        n = end;
        continue;
      }
      for (; n < end; ++n) {
        ++count.samples;
        const auto c = a_.corner_of(RayGeometry::sample_point(ray, n));
        float s1[3] = {0, 0, 0}, s2[3] = {0, 0, 0}, alpha1 = 0, alpha2 = 0, v1 = 0, v2 = 0;
        const bool has1 = a_.evaluate(ray, c, s1, alpha1, v1, count);
        const bool has2 = b_.evaluate(ray, c, s2, alpha2, v2, count);
        if (!has1 && !has2) continue;
        float w1 = has1 ? wa_.at(v1).raw : 0.0f;
        float w2 = has2 ? wb_.at(v2).raw : 0.0f;
        if (w1 + w2 > 1.0f) {
          const float scale = 1.0f / (w1 + w2);
          w1 *= scale, w2 *= scale;
        }
        const float alpha = w1 * alpha1 + w2 * alpha2;
        const float t = 1.0f - acc.a;
        acc.r += t * (w1 * alpha1 * s1[0] + w2 * alpha2 * s2[0]);
        acc.g += t * (w1 * alpha1 * s1[1] + w2 * alpha2 * s2[1]);
        acc.b += t * (w1 * alpha1 * s1[2] + w2 * alpha2 * s2[2]);
        acc.a += t * alpha;
        if (acc.a >= ert) return true;
      }
    }
    return false;
  }

 private:
  const Marcher<uint8_t> a_, b_;  // values come from the gradient volumes: the type is not used
  const TfTable& wa_;
  const TfTable& wb_;
};

}  // namespace render::internal

#endif  // RENDER_SRC_FUSED_MARCH_H_
