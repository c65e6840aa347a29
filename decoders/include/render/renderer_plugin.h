// The renderer plugin ABI: what a shared library exports so that a program finds its renderers at
// run time (`v4d render --renderer NAME`; render/plugin_loader.h loads them). A plugin is built
// against these headers and loaded into a program built from the same v4d: it calls the
// program's render and v4d functions, which the program exports (the v4d tool is linked with
// ENABLE_EXPORTS), and links none of v4d itself. decoders/plugins/xray is a whole example:
//
//   v4d::Status register_mine(v4d_renderer_registry* registry) {
//     return render::add_renderer(registry, "mine", [] { return std::make_unique<MyRenderer>(); });
//   }
//   V4D_RENDERER_PLUGIN(register_mine)
//
// The plugin exports one symbol, the table v4d_renderer_plugin (dav1d's muxers are such tables):
// the API version it was built against, then its registration function. The loader reads the
// version before it calls anything, and refuses a plugin whose version is not its own.
#ifndef RENDER_RENDERER_PLUGIN_H_
#define RENDER_RENDERER_PLUGIN_H_

#include <cstdint>
#include <exception>
#include <string>

#include "render/renderer.h"
#include "v4d/status.h"

// The version of this ABI: the table below and every type a renderer shares with the program
// (render::Renderer and what its calls take and return). Any change to them bumps it.
#define V4D_RENDERER_PLUGIN_API_VERSION 1u

extern "C" {

// The loader's registry, valid only during the registration call: a plugin keeps no pointer to it.
struct v4d_renderer_registry;

struct v4d_renderer_plugin_info {
  // V4D_RENDERER_PLUGIN_API_VERSION as the plugin saw it. First, so that every version finds it
  // at the same offset.
  uint32_t api_version;
  // Adds the plugin's renderers with render::add_renderer. 0 on success; anything else fails the
  // plugin, and none of its renderers is kept (the reason, if any, from render::registration_failed).
  int (*register_renderers)(v4d_renderer_registry* registry);
};

}  // extern "C"

// The name of the exported table, for the loader's dlsym.
#define V4D_RENDERER_PLUGIN_SYMBOL "v4d_renderer_plugin"

namespace render {

// Adds a renderer made by `factory` under `name` (kInvalidArgument for an empty name or one the
// same plugin added already). A name another plugin or the program holds is reported by the
// loader once the registration has returned: the first one stays.
v4d::Status add_renderer(v4d_renderer_registry* registry, std::string name, RendererFactory factory);

// Says why the registration fails, for the loader's message.
void registration_failed(v4d_renderer_registry* registry, const v4d::Status& reason);

}  // namespace render

// Defines the exported table for `register_function`, a v4d::Status(v4d_renderer_registry*): a
// failed Status or an exception fails the plugin with its message.
#define V4D_RENDERER_PLUGIN(register_function)                                                  \
  namespace {                                                                                   \
  int v4d_register_renderers_wrapper(v4d_renderer_registry* registry) {                         \
    try {                                                                                       \
      const v4d::Status status = register_function(registry);                                   \
      if (status.ok()) return 0;                                                                \
      render::registration_failed(registry, status);                                            \
    } catch (const std::exception& e) {                                                         \
      render::registration_failed(registry, v4d::Status(v4d::ErrorCode::kInternal, e.what()));  \
    } catch (...) {                                                                             \
      render::registration_failed(registry, v4d::Status(v4d::ErrorCode::kInternal, "threw"));   \
    }                                                                                           \
    return 1;                                                                                   \
  }                                                                                             \
  }                                                                                             \
  extern "C" __attribute__((visibility("default"))) const v4d_renderer_plugin_info              \
      v4d_renderer_plugin{V4D_RENDERER_PLUGIN_API_VERSION, v4d_register_renderers_wrapper};

#endif  // RENDER_RENDERER_PLUGIN_H_
