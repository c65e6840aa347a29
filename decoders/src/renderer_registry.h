// The renderer registry's door for the plugin loader: a plugin's renderers are registered with
// the file they came from, and never replace one registered before.
#ifndef RENDER_SRC_RENDERER_REGISTRY_H_
#define RENDER_SRC_RENDERER_REGISTRY_H_

#include <optional>
#include <string>

#include "render/renderer.h"

namespace render {

// Registers `factory` under `name`, from the plugin file `plugin`, unless the name is held:
// then nothing changes and the holder is returned ("built into the program" or its file).
std::optional<std::string> register_plugin_renderer(std::string name, RendererFactory factory, std::string plugin);

}  // namespace render

#endif  // RENDER_SRC_RENDERER_REGISTRY_H_
