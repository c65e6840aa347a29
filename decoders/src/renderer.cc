#include "render/renderer.h"

#include <map>
#include <mutex>

#include "render/ray_caster.h"

namespace render {
namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, RendererFactory, std::less<>> factories;
  Registry() {
    factories["raycast"] = [] { return std::unique_ptr<Renderer>(new RayCaster()); };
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
  r.factories[std::move(name)] = std::move(factory);
}

v4d::Result<std::unique_ptr<Renderer>> make_renderer(std::string_view name) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  auto it = r.factories.find(name);
  if (it == r.factories.end()) {
    return v4d::Status(v4d::ErrorCode::kNotFound, "no renderer named '" + std::string(name) + "'");
  }
  return it->second();
}

std::vector<std::string> renderer_names() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [name, factory] : r.factories) names.push_back(name);
  return names;
}

}  // namespace render
