// A second renderer, written against the public renderer interface only, to show how a third
// party plugs one in: a digitally reconstructed radiograph (the thesis's fluoroscopy-like view).
// Each ray integrates an attenuation μ(v) = max(v − level, 0) · μ_per_unit along its samples
// (Beer–Lambert) and the pixel shows the transmitted intensity exp(−Σ μ·Δ), inverted so dense
// matter is bright. Voxels come from the brick frame's volume with nearest-voxel sampling.
#ifndef V4D_PLUGINS_XRAY_RENDERER_H_
#define V4D_PLUGINS_XRAY_RENDERER_H_

#include "render/renderer.h"

namespace xray {

// Registers "xray" with render::register_renderer.
void register_xray_renderer();

}  // namespace xray

#endif  // V4D_PLUGINS_XRAY_RENDERER_H_
