// Brick frames from the format readers: an MVD or DLLO file, or any dense VolumeSequence (NIfTI,
// raw, a phantom), step after step, each frame saying what changed since the previous one.
//
// Changed regions come at 8³ granularity: the format's changed blocks or octants, cut to the
// pieces whose voxels differ. Where the format does not track changes (a new GOV's first step, a DLLO key frame, a dense
// source) the source compares the step with the previous one it returned, region by region, so
// reuse continues across GOV boundaries. After open or seek the first frame has all_changed set.
#ifndef RENDER_BRICK_SOURCE_H_
#define RENDER_BRICK_SOURCE_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string_view>

#include "dllo/reader.h"
#include "mvd/reader.h"
#include "render/brick_frame.h"
#include "v4d/status.h"
#include "v4d/volume_sequence.h"

namespace render {

class BrickSource {
 public:
  virtual ~BrickSource() = default;
  virtual std::string_view format() const = 0;  // "mvd", "dllo", "dense"
  virtual const v4d::VolumeInfo& info() const = 0;
  virtual uint32_t step_count() const = 0;
  // The next next() returns step t.
  virtual v4d::Status seek(uint32_t t) = 0;
  // Decodes the next step. kNotFound after the last. A frame stays valid until the second next()
  // after it, so one thread may decode step t + 1 while others render step t.
  virtual v4d::Result<const BrickFrame*> next() = 0;
  // Does now what it can of the next next() without touching a frame it returned: where the next
  // step begins a group of volumes (an MVD GOV, a DLLO key frame), the reader decodes it, and
  // next() is left to rebuild the volume. 4D playback calls it on its decode thread once a step
  // is handed over, so that such a step, which costs two or three ordinary ones to decode, is
  // decoded while the step before it renders (unless a look-ahead reader decodes it already,
  // mvd_brick_source). The default does nothing.
  virtual void prefetch() {}
};

// lookahead: a second reader of the same file, or null. With it, a thread of the source's own
// decodes each group of volumes' first step (an MVD GOV's first step, a DLLO key frame) ahead,
// beside the steps before it; without, prefetch() decodes it one step ahead.
std::unique_ptr<BrickSource> mvd_brick_source(std::unique_ptr<mvd::Reader> reader, std::unique_ptr<mvd::Reader> lookahead = nullptr);
std::unique_ptr<BrickSource> dllo_brick_source(std::unique_ptr<dllo::Reader> reader, std::unique_ptr<dllo::Reader> lookahead = nullptr);
// Every step one voxel brick; changes found by comparing successive steps. compare_steps = false
// leaves the comparison out and marks every frame all_changed: for a renderer that draws each
// step afresh (RegularRayCaster), whose cycle it would lengthen by a pass over two volumes.
std::unique_ptr<BrickSource> dense_brick_source(std::unique_ptr<v4d::VolumeSequence> sequence, bool compare_steps = true);

// An .mvd or .dllo file (by its magic bytes).
v4d::Result<std::unique_ptr<BrickSource>> open_brick_source(const std::filesystem::path& path);

// The regions where a and b differ: of the cubes of `edge` voxels on a grid (clipped to the
// volume) that hold a difference, each shrunk to the smallest box holding its differing voxels.
std::vector<VoxelBox> changed_regions(const v4d::Volume& a, const v4d::Volume& b, uint32_t edge = 8);

}  // namespace render

#endif  // RENDER_BRICK_SOURCE_H_
