// The renderer interface: anything that turns a brick frame (or a dense volume), a camera and a
// transfer function into an image. Renderers outside the libraries plug in by implementing it and
// registering a factory under a name, from a shared library loaded at run time
// (render/renderer_plugin.h; decoders/plugins/xray is a small one).
#ifndef RENDER_RENDERER_H_
#define RENDER_RENDERER_H_

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "render/brick_frame.h"
#include "render/camera.h"
#include "render/transfer_function.h"
#include "v4d/image.h"
#include "v4d/status.h"
#include "v4d/thread_pool.h"
#include "v4d/volume.h"

namespace render {

enum class RenderMode : uint8_t { kComposite, kMip };

struct RenderSettings {
  Camera camera;
  TransferFunction tf;
  RenderMode mode = RenderMode::kComposite;
  double ert_threshold = 0.99;             // early ray termination; 1 = off
  // Adaptive rendering (thesis 3.3.3), for renderers that support it: regions whose voxel
  // variance is at most tau (stored units²) render as their mean, in closed form. 0 = exact.
  double tau = 0;
  std::array<double, 3> background{0, 0, 0};
  v4d::ThreadPool* pool = nullptr;         // nullptr = v4d::default_thread_pool()
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual std::string_view name() const = 0;
  // Renders one step. A stateful renderer may reuse what it kept from the previous call when the
  // frame says what changed and the settings are the same.
  virtual v4d::Result<v4d::ImageRgbaF> render(const BrickFrame& frame, const RenderSettings& settings) = 0;
  // The same into `out`, whose memory a renderer may reuse: 4D playback renders every step into
  // one image, where a fresh image per step would be faulted in page by page (4 MiB at 512²).
  // The default moves render()'s image into it.
  virtual v4d::Status render_into(const BrickFrame& frame, const RenderSettings& settings, v4d::ImageRgbaF& out);
  // Renders one step and says where its image is: `scratch`, into which the default renders
  // (render_into), or an image the renderer keeps, valid and unchanged until its next call. 4D
  // playback shows every step from here, so the image a reusing renderer keeps for the next
  // frame is not copied out each step (4 MiB at 512², and in the first step fresh pages).
  virtual v4d::Result<const v4d::ImageRgbaF*> render_view(const BrickFrame& frame, const RenderSettings& settings,
                                                          v4d::ImageRgbaF& scratch);
  // The dense path: one plain volume. The default wraps it in a frame with one brick.
  virtual v4d::Result<v4d::ImageRgbaF> render_volume(const v4d::Volume& volume, const v4d::VolumeInfo& info,
                                                     const RenderSettings& settings);
  // Look-ahead for 4D playback (render/playback.h). A renderer whose first frame costs more when
  // it keeps state for the next one returns true; playback then decodes the second step before
  // rendering the first (that decode is not overlapped) and announces it with expect_next.
  virtual bool wants_lookahead() const { return false; }
  // The frame that will follow the next render(), with the same settings: a hint for that one
  // render, which may use it to keep only what `next` will reuse. The image does not depend on it
  // beyond rounding. `next` need not outlive the call.
  virtual void expect_next(const BrickFrame& next) { (void)next; }
};

// A frame holding `volume` whole, as one changed voxel brick.
BrickFrame dense_frame(const v4d::Volume& volume, const v4d::VolumeInfo& info);

using RendererFactory = std::function<std::unique_ptr<Renderer>()>;
// Registers a renderer built into the program under `name` (replacing one of the same name).
// "raycast" is built in; plugins add theirs through render/plugin_loader.h.
void register_renderer(std::string name, RendererFactory factory);
// kNotFound for a name no one registered; kInternal when the factory fails (throws, or makes none).
v4d::Result<std::unique_ptr<Renderer>> make_renderer(std::string_view name);
std::vector<std::string> renderer_names();

struct RendererInfo {
  std::string name;
  std::string plugin;  // the file it was loaded from; empty for one built into the program
};
// Every registered renderer, sorted by name.
std::vector<RendererInfo> registered_renderers();

}  // namespace render

#endif  // RENDER_RENDERER_H_
