// A renderer plugin, written against the public renderer interface only, to show how a third
// party plugs one in: a digitally reconstructed radiograph (the thesis's fluoroscopy-like view).
// Each ray integrates an attenuation μ(v) = max(v − level, 0) · μ_per_unit along its samples
// (Beer–Lambert) and the pixel shows the transmitted intensity exp(−Σ μ·Δ), inverted so dense
// matter is bright. Voxels come from the brick frame's volume with nearest-voxel sampling.
#include <algorithm>
#include <cmath>
#include <memory>

#include "render/renderer_plugin.h"

namespace xray {
namespace {

class XrayRenderer final : public render::Renderer {
 public:
  std::string_view name() const override { return "xray"; }

  v4d::Result<v4d::ImageRgbaF> render(const render::BrickFrame& frame, const render::RenderSettings& settings) override {
    if (!frame.info || !frame.volume || frame.volume->dims() != frame.info->dims) {
      return v4d::Status(v4d::ErrorCode::kInvalidArgument, "xray: the frame has no matching volume");
    }
    V4D_ASSIGN_OR_RETURN(auto geometry, render::RayGeometry::make(settings.camera, *frame.info));
    // The TF's MIP window sets what counts as matter: attenuation starts at its low end and the
    // whole window's thickness of the volume's smallest side darkens to e^-4.
    const auto window = settings.tf.mip_window();
    const v4d::Dims d = frame.volume->dims();
    const double depth = std::min({d.x, d.y, d.z}) * geometry.min_spacing();
    const double mu_per_unit = 4.0 / ((window[1] - window[0]) * depth);
    const double step = geometry.sample_distance();
    v4d::ImageRgbaF image(settings.camera.width, settings.camera.height);
    v4d::ThreadPool& pool = settings.pool ? *settings.pool : v4d::default_thread_pool();
    v4d::visit_voxel_type(frame.volume->type(), [&](auto tag) {
      using T = decltype(tag);
      const auto voxels = frame.volume->voxels<T>();
      pool.parallel_for(image.height, [&](size_t y) {
        for (uint32_t x = 0; x < image.width; ++x) {
          const auto ray = geometry.ray(x, static_cast<uint32_t>(y));
          double optical_depth = 0;
          for (int32_t n = ray.first; n <= ray.last; ++n) {
            const auto p = render::RayGeometry::sample_point(ray, n);
            auto at = [](float c, uint32_t size) {
              return static_cast<uint32_t>(std::clamp<int64_t>(static_cast<int64_t>(std::floor(c + 0.5f)), 0, int64_t{size} - 1));
            };
            const double v = static_cast<double>(voxels[frame.volume->index(at(p[0], d.x), at(p[1], d.y), at(p[2], d.z))]);
            optical_depth += std::max(v - window[0], 0.0) * mu_per_unit * step;
          }
          const float g = static_cast<float>(1.0 - std::exp(-optical_depth));
          float* out = image.at(x, static_cast<uint32_t>(y));
          out[0] = out[1] = out[2] = g;
          out[3] = 1;
        }
      });
    });
    return image;
  }
};

v4d::Status register_xray(v4d_renderer_registry* registry) {
  return render::add_renderer(registry, "xray", [] { return std::make_unique<XrayRenderer>(); });
}

}  // namespace
}  // namespace xray

V4D_RENDERER_PLUGIN(xray::register_xray)
