// A plugin whose registration adds a renderer ("half") and then throws, out of its C function
// (no V4D_RENDERER_PLUGIN to catch it): the loader reports it and keeps none of its renderers.
#include <memory>
#include <stdexcept>

#include "render/ray_caster.h"
#include "render/renderer_plugin.h"

namespace {
int register_then_throw(v4d_renderer_registry* registry) {
  (void)render::add_renderer(registry, "half", [] { return std::make_unique<render::RayCaster>(); });
  throw std::runtime_error("out of licences");
}
}  // namespace

extern "C" __attribute__((visibility("default"))) const v4d_renderer_plugin_info v4d_renderer_plugin{
    V4D_RENDERER_PLUGIN_API_VERSION, register_then_throw};
