// The CPU reference ray-caster (spec/rendering.md) and the regular ray-caster baseline.
//
// Both run one kernel: samples on each ray's lattice, trilinear values and central-difference
// gradients, a TF table, Blinn-Phong headlight shading, front-to-back compositing, early ray
// termination and a min–max grid (8³ cells) that skips transparent space exactly. Pixels are
// computed independently in 32×32 tiles spread over the pool, so the image does not depend on the
// thread count.
//
// RayCaster renders brick frames block-wise: the volume is cut into render blocks (32³ by default),
// each ray into the runs of samples each block owns, and each run is composited on its own into a
// partial pixel, then the partials front to back (the *over* operator, thesis eq. 2.7). Runs inside
// regions of one value are composited in closed form (eq. 3.5, 3.6). Between frames of one
// playback (same settings, frame.all_changed false) it keeps the partials and recomputes only the
// runs that pass within the stencil's reach of a changed voxel or through a cell whose class or
// closed-form value changed (src/dirty_region.h): the image is bit-identical to rendering the
// frame afresh. When more than reuse_limit (60 %) of the pixels the volume covers cross a block
// with a change, reuse costs more than it saves: the frame is rendered by marching whole rays
// (equal within rounding with ERT off; with ERT, whole and block-wise rays stop at different
// samples, within its bound) and reuse resumes after a frame that changes less. A frame rendered
// afresh keeps partials only for the next one: told by playback that the next will be cast again
// beyond that share (expect_next), it marches whole rays and keeps none.
//
// With settings.tau > 0 (adaptive rendering, thesis 3.3.3) 8³ cells whose voxel variance is at most
// tau are composited in closed form at their mean: faster, and no longer the reference image.
//
// render_regular is the baseline a user would otherwise run: the same kernel over the dense volume
// in one pass per ray, min–max skipping and ERT, with no bricks, no closed form and no reuse.
#ifndef RENDER_RAY_CASTER_H_
#define RENDER_RAY_CASTER_H_

#include <cstdint>
#include <array>
#include <memory>
#include <vector>

#include "render/renderer.h"

namespace render {

struct RayCasterOptions {
  // Render-block edge in voxels: a multiple of 8, 8..256. 16 rather than 32: on the 32-step
  // phantoms at 256×256×128 (2 threads) later vessels cycles 7.9 → 6.9 ms, the heart's 14.7 →
  // 14.1, the abdomen's the same; `v4d demo --noise 0` (128×128×64) 22 → 5 ms. Blocks of 8
  // sample 28 % less than 16 but cost more in segments walked and kept.
  uint32_t block_edge = 16;
  // false: march every ray whole, no partial images (the regular ray-caster; with closed_form
  // off, render_regular). The min–max grid and gradients are kept between frames either way and
  // updated from the frame's changes, so frames of one volume under a moving camera pay for them
  // once.
  bool partials = true;
  bool reuse = true;         // keep partial images between frames
  bool closed_form = true;   // composite runs through constant regions in closed form
  // Reuse only while at most this share of the pixels the volume covers have rays through a
  // block with a change (above it, whole rays are faster); 1 = always reuse.
  double reuse_limit = 0.6;
  // Four neighbouring pixels are cast together in SSE lanes (whole rays, and block-wise pixels
  // cast again) where the settings allow it: composite mode, no gradient-dependent opacity.
  // The images are bit-identical either way; false casts pixel by pixel (for tests and timing).
  bool packets = true;
  // The packet kernel runs its AVX2 build where the CPU has AVX2 (same pixels, bit for bit);
  // false keeps it to the baseline SSE2 build (for tests and timing).
  bool wide_vectors = true;
};

struct RenderStats {
  uint64_t samples = 0;           // samples interpolated
  uint64_t shaded_samples = 0;    // of those, with a gradient computed
  uint64_t closed_form_runs = 0;  // runs composited in closed form
  uint64_t pixels_rendered = 0;   // pixels whose rays were (re)cast
  uint64_t blocks_dirty = 0, blocks_total = 0;
  bool reused = false;            // partials of the previous frame were reused
  bool whole_rays = false;        // too much changed: rays were marched whole, no partials kept
};

class RayCaster final : public Renderer {
 public:
  explicit RayCaster(const RayCasterOptions& options = {});
  ~RayCaster() override;
  std::string_view name() const override { return "raycast"; }
  v4d::Result<v4d::ImageRgbaF> render(const BrickFrame& frame, const RenderSettings& settings) override;
  // Copies the kept image into `out` (the caster keeps its own for the next frame's reuse).
  v4d::Status render_into(const BrickFrame& frame, const RenderSettings& settings, v4d::ImageRgbaF& out) override;
  // The kept image itself, valid until the next call (`scratch` is not used).
  v4d::Result<const v4d::ImageRgbaF*> render_view(const BrickFrame& frame, const RenderSettings& settings,
                                                  v4d::ImageRgbaF& scratch) override;
  // Looks ahead when it keeps partials between frames: a first frame whose successor will be cast
  // again mostly anyway (above reuse_limit) marches whole rays and keeps nothing.
  bool wants_lookahead() const override;
  void expect_next(const BrickFrame& next) override;
  const RenderStats& last_stats() const;
  // Forgets the kept partials (and an expected next frame): the next frame renders afresh.
  void reset();

 private:
  // Renders into the kept image and returns it.
  v4d::Result<const v4d::ImageRgbaF*> render_kept(const BrickFrame& frame, const RenderSettings& settings);

  struct State;
  std::unique_ptr<State> state_;
};

// The regular ray-caster baseline on a dense volume, from scratch (its min–max grid and gradients
// built in the call): what each step of a 4D series costs it.
v4d::Result<v4d::ImageRgbaF> render_regular(const v4d::Volume& volume, const v4d::VolumeInfo& info,
                                            const RenderSettings& settings, RenderStats* stats = nullptr);
// The same for the steps of a series, one after the other: each computed from scratch like
// render_regular, with the memory of its grid, gradients and image kept from step to step, as any
// renderer playing a series keeps it (a fresh 16 bytes per voxel of gradients is faulted in by
// the kernel page by page, every step). As a Renderer it draws each frame's volume whole and
// ignores what the frame says changed, so that 4D playback (render/playback.h) gives the
// baseline the pipeline it gives reuse: the next step read beside this one's render.
class RegularRayCaster final : public Renderer {
 public:
  RegularRayCaster();
  std::string_view name() const override { return "regular"; }
  v4d::Result<v4d::ImageRgbaF> render(const BrickFrame& frame, const RenderSettings& settings) override;
  v4d::Status render_into(const BrickFrame& frame, const RenderSettings& settings, v4d::ImageRgbaF& out) override;
  v4d::Result<v4d::ImageRgbaF> render(const v4d::Volume& volume, const v4d::VolumeInfo& info, const RenderSettings& settings,
                                      RenderStats* stats = nullptr);
  // The same into `out`, whose memory is reused (Renderer::render_into): a series played into one
  // image is not faulted in afresh every step, as reuse's playback is not.
  v4d::Status render_into(const v4d::Volume& volume, const v4d::VolumeInfo& info, const RenderSettings& settings,
                          v4d::ImageRgbaF& out, RenderStats* stats = nullptr);
  const RenderStats& last_stats() const { return caster_.last_stats(); }

 private:
  RayCaster caster_;
};
// The options that make a RayCaster the regular ray-caster (for frames of one volume).
RayCasterOptions regular_ray_caster_options();

// Multimodality fusion (thesis appendix B, spec/rendering.md §5): a second volume of the same
// geometry, registered to the first, with its own transfer function; each sample mixes the two
// with integration factors α(v1), β(v2) (scaled to α + β = 1 where they sum above 1).
struct Fusion {
  TransferFunction second_tf;
  // (value, factor) control points, factors in [0, 1], piecewise linear; empty = 0.5 everywhere.
  std::vector<std::array<double, 2>> first_weight, second_weight;
};
// Renders the fused pair with whole rays (no partials), shading each volume with its own TF's
// coefficients; settings.tf is the first volume's.
v4d::Result<v4d::ImageRgbaF> render_fused(const v4d::Volume& first, const v4d::Volume& second, const v4d::VolumeInfo& info,
                                          const RenderSettings& settings, const Fusion& fusion, RenderStats* stats = nullptr);

}  // namespace render

#endif  // RENDER_RAY_CASTER_H_
