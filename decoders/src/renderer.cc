#include "render/renderer.h"

#include <exception>
#include <map>
#include <mutex>

#include "render/ray_caster.h"
#include "renderer_registry.h"

namespace render {
namespace {

struct Entry {
  RendererFactory factory;
  std::string plugin;  // empty: built into the program
};

struct Registry {
  std::mutex mutex;
  std::map<std::string, Entry, std::less<>> entries;
  Registry() {
    entries["raycast"] = {[] { return std::unique_ptr<Renderer>(new RayCaster()); }, {}};
  }
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

v4d::Status Renderer::render_into(const BrickFrame& frame, const RenderSettings& settings, v4d::ImageRgbaF& out) {
  V4D_ASSIGN_OR_RETURN(out, render(frame, settings));
  return v4d::Status();
}

v4d::Result<const v4d::ImageRgbaF*> Renderer::render_view(const BrickFrame& frame, const RenderSettings& settings,
                                                          v4d::ImageRgbaF& scratch) {
  V4D_RETURN_IF_ERROR(render_into(frame, settings, scratch));
  return &scratch;
}

BrickFrame dense_frame(const v4d::Volume& volume, const v4d::VolumeInfo& info) {
  BrickFrame frame;
  frame.info = &info;
  frame.volume = &volume;
  const VoxelBox whole{{0, 0, 0}, volume.dims()};
  frame.bricks.push_back({whole, BrickKind::kVoxels, 0, true});
  frame.all_changed = true;
  frame.changed.push_back(whole);
  return frame;
}

v4d::Result<v4d::ImageRgbaF> Renderer::render_volume(const v4d::Volume& volume, const v4d::VolumeInfo& info,
                                                     const RenderSettings& settings) {
  return render(dense_frame(volume, info), settings);
}

void register_renderer(std::string name, RendererFactory factory) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  r.entries[std::move(name)] = {std::move(factory), {}};
}

std::optional<std::string> register_plugin_renderer(std::string name, RendererFactory factory, std::string plugin) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  if (auto it = r.entries.find(name); it != r.entries.end()) {
    return it->second.plugin.empty() ? "built into the program" : it->second.plugin;
  }
  r.entries[std::move(name)] = {std::move(factory), std::move(plugin)};
  return std::nullopt;
}

v4d::Result<std::unique_ptr<Renderer>> make_renderer(std::string_view name) {
  RendererFactory factory;
  {
    Registry& r = registry();
    std::lock_guard lock(r.mutex);
    auto it = r.entries.find(name);
    if (it == r.entries.end()) {
      return v4d::Status(v4d::ErrorCode::kNotFound, "no renderer named '" + std::string(name) + "'");
    }
    factory = it->second.factory;
  }
  // A plugin's factory is code from outside: its failure is an error, not a crash.
  std::unique_ptr<Renderer> renderer;
  try {
    renderer = factory();
  } catch (const std::exception& e) {
    return v4d::Status(v4d::ErrorCode::kInternal, "renderer '" + std::string(name) + "' could not be made: " + e.what());
  } catch (...) {
    return v4d::Status(v4d::ErrorCode::kInternal, "renderer '" + std::string(name) + "' could not be made: it threw");
  }
  if (!renderer) return v4d::Status(v4d::ErrorCode::kInternal, "renderer '" + std::string(name) + "' could not be made");
  return renderer;
}

std::vector<std::string> renderer_names() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [name, entry] : r.entries) names.push_back(name);
  return names;
}

std::vector<RendererInfo> registered_renderers() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<RendererInfo> infos;
  for (const auto& [name, entry] : r.entries) infos.push_back({name, entry.plugin});
  return infos;
}

}  // namespace render
