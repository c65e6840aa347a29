// A plugin with two renderers, one named as the built-in ray-caster: that one is refused, naming
// the holder, and "clash" is kept (from the first file that has it).
#include <memory>

#include "render/ray_caster.h"
#include "render/renderer_plugin.h"

namespace {
v4d::Status register_two(v4d_renderer_registry* registry) {
  V4D_RETURN_IF_ERROR(render::add_renderer(registry, "raycast", [] { return std::make_unique<render::RayCaster>(); }));
  return render::add_renderer(registry, "clash", [] { return std::make_unique<render::RayCaster>(); });
}
}  // namespace

V4D_RENDERER_PLUGIN(register_two)
