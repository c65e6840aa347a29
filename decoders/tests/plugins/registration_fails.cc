// A plugin whose registration adds a renderer ("half-failed") and then returns an error: the
// loader reports its message and keeps none of its renderers.
#include <memory>

#include "render/ray_caster.h"
#include "render/renderer_plugin.h"

namespace {
v4d::Status register_then_fail(v4d_renderer_registry* registry) {
  V4D_RETURN_IF_ERROR(render::add_renderer(registry, "half-failed", [] { return std::make_unique<render::RayCaster>(); }));
  return v4d::Status(v4d::ErrorCode::kUnsupported, "needs a GPU");
}
}  // namespace

V4D_RENDERER_PLUGIN(register_then_fail)
