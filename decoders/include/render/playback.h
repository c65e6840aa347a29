// 4D playback: render steps [first, first + count) of a brick source with one renderer and fixed
// settings (so a reusing renderer re-renders only what changed), decoding the next step on its own
// thread while the current one renders (the thesis's chapter 6 pipeline). For a renderer that
// asks (Renderer::wants_lookahead), the second step is decoded before the first renders and
// announced to it (Renderer::expect_next), so that the first frame keeps only what the second
// will reuse.
#ifndef RENDER_PLAYBACK_H_
#define RENDER_PLAYBACK_H_

#include <cstdint>
#include <functional>

#include "render/brick_source.h"
#include "render/renderer.h"

namespace render {

struct PlaybackTiming {
  double decode_ms = 0;  // waiting for the step's frame (the part of decoding not overlapped)
  double render_ms = 0;
};

// Called once per step with its image; an error stops playback and is returned.
using FrameSink = std::function<v4d::Status(const BrickFrame& frame, const v4d::ImageRgbaF& image, const PlaybackTiming& timing)>;

v4d::Status play(BrickSource& source, Renderer& renderer, const RenderSettings& settings, uint32_t first, uint32_t count,
                 const FrameSink& sink, bool overlap_decoding = true);

}  // namespace render

#endif  // RENDER_PLAYBACK_H_
