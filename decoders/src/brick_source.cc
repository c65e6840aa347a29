#include "render/brick_source.h"

#include <algorithm>
#include <cstring>
#include <fstream>

namespace render {
namespace {

using v4d::ErrorCode;
using v4d::Status;

// The smallest box holding every voxel of `box` where a and b differ; extent 0 when none does.
// Tight boxes matter to reuse: a renderer grows each changed box by its stencil reach, and a
// whole 8³ piece grown so spills into the render blocks on every side of it.
VoxelBox differing_bounds(const v4d::Volume& a, const v4d::Volume& b, const VoxelBox& box) {
  const size_t vs = v4d::voxel_size(b.type());
  uint32_t lo[3] = {UINT32_MAX, UINT32_MAX, UINT32_MAX}, hi[3] = {0, 0, 0};
  for (uint32_t z = box.origin.z; z < box.origin.z + box.extent.z; ++z) {
    for (uint32_t y = box.origin.y; y < box.origin.y + box.extent.y; ++y) {
      const size_t at = static_cast<size_t>(b.index(box.origin.x, y, z)) * vs;
      const uint8_t* pa = a.bytes().data() + at;
      const uint8_t* pb = b.bytes().data() + at;
      if (std::memcmp(pa, pb, size_t{box.extent.x} * vs) == 0) continue;
      uint32_t first = 0, last = box.extent.x - 1;
      while (std::memcmp(pa + first * vs, pb + first * vs, vs) == 0) ++first;
      while (std::memcmp(pa + last * vs, pb + last * vs, vs) == 0) --last;
      const uint32_t row_lo[3] = {box.origin.x + first, y, z}, row_hi[3] = {box.origin.x + last, y, z};
      for (int axis = 0; axis < 3; ++axis) {
        lo[axis] = std::min(lo[axis], row_lo[axis]);
        hi[axis] = std::max(hi[axis], row_hi[axis]);
      }
    }
  }
  if (lo[0] == UINT32_MAX) return VoxelBox{box.origin, {0, 0, 0}};
  return VoxelBox{{lo[0], lo[1], lo[2]}, {hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1}};
}

// The pieces (cubes of `edge` voxels on each box's own grid, clipped to it) of `boxes` where a
// and b differ, each shrunk to the voxels that differ.
std::vector<VoxelBox> refine_changes(const v4d::Volume& a, const v4d::Volume& b, const std::vector<VoxelBox>& boxes,
                                     uint32_t edge = 8) {
  std::vector<VoxelBox> out;
  for (const VoxelBox& box : boxes) {
    const v4d::Dims o = box.origin, e = box.extent;
    for (uint32_t z = o.z; z < o.z + e.z; z += edge)
      for (uint32_t y = o.y; y < o.y + e.y; y += edge)
        for (uint32_t x = o.x; x < o.x + e.x; x += edge) {
          const VoxelBox piece{{x, y, z}, {std::min(edge, o.x + e.x - x), std::min(edge, o.y + e.y - y), std::min(edge, o.z + e.z - z)}};
          const VoxelBox bounds = differing_bounds(a, b, piece);
          if (bounds.extent.x != 0) out.push_back(bounds);
        }
  }
  return out;
}

// What every source does around its format's decoding: keep the previous step, and turn "the
// format cannot say" into a region-by-region comparison.
class SourceBase : public BrickSource {
 public:
  v4d::Status seek(uint32_t t) override {
    V4D_RETURN_IF_ERROR(seek_format(t));
    have_previous_ = false;
    return Status();
  }

  v4d::Result<const BrickFrame*> next() override {
    // Decode into the buffers of the frame before last: the last frame stays valid meanwhile.
    const int at = 1 - last_;
    const v4d::Volume& previous = volumes_[last_];
    BrickFrame& frame = frames_[at];
    frame = BrickFrame{};
    frame.info = &info();
    frame.volume = &volumes_[at];
    bool tracked = false;
    auto status = decode_next(volumes_[at], frame, tracked);
    if (!status.ok()) {
      have_previous_ = false;
      return status;
    }
    if (!have_previous_) {
      frame.all_changed = true;
      frame.changed.assign(1, VoxelBox{{0, 0, 0}, info().dims});
    } else {
      frame.all_changed = false;
      // The format's changed regions are whole blocks or octants; keep only the parts (8³) whose
      // voxels differ, so a renderer re-renders no more than what it must.
      frame.changed = tracked ? refine_changes(previous, volumes_[at], frame.changed) : changed_regions(previous, volumes_[at]);
    }
    have_previous_ = true;
    last_ = at;
    return &frame;
  }

 protected:
  virtual v4d::Status seek_format(uint32_t t) = 0;
  // Decodes into `volume`, fills bricks and, where the format tracks them, changed (tracked=true).
  virtual v4d::Status decode_next(v4d::Volume& volume, BrickFrame& frame, bool& tracked) = 0;

 private:
  v4d::Volume volumes_[2];
  BrickFrame frames_[2];
  int last_ = 0;  // the buffers of the frame last returned
  bool have_previous_ = false;
};

class MvdSource final : public SourceBase {
 public:
  explicit MvdSource(std::unique_ptr<mvd::Reader> reader) : reader_(std::move(reader)) {}
  std::string_view format() const override { return "mvd"; }
  const v4d::VolumeInfo& info() const override { return reader_->info().volume; }
  uint32_t step_count() const override { return reader_->info().step_count; }

 protected:
  v4d::Status seek_format(uint32_t t) override {
    last_gov_ = UINT32_MAX;
    return reader_->seek(t);
  }
  v4d::Status decode_next(v4d::Volume& volume, BrickFrame& frame, bool& tracked) override {
    V4D_ASSIGN_OR_RETURN(const mvd::StepFrame* step, reader_->next());
    V4D_RETURN_IF_ERROR(reader_->reconstruct(volume));
    frame.step = step->step;
    frame.background = 0;
    // Within a GOV the table says which blocks changed; a new GOV renumbers its KeyBlocks.
    tracked = step->gov == last_gov_;
    last_gov_ = step->gov;
    for (uint64_t loc = 0; loc < step->table.size(); ++loc) {
      const VoxelBox box = VoxelBox{reader_->block_origin(loc), reader_->block_shape(loc)};
      const bool changed = step->changed[loc] != 0;
      if (tracked && changed) frame.changed.push_back(box);
      const uint32_t index = step->table[loc];
      if (index == mvd::kEmptyBlock) continue;
      V4D_ASSIGN_OR_RETURN(mvd::KeyBlockView kb, reader_->keyblock(index));
      frame.bricks.push_back({box, kb.kind == mvd::KeyBlockKind::kHomogeneous ? BrickKind::kHomogeneous : BrickKind::kVoxels,
                              kb.value, changed});
    }
    return Status();
  }

 private:
  std::unique_ptr<mvd::Reader> reader_;
  uint32_t last_gov_ = UINT32_MAX;
};

class DlloSource final : public SourceBase {
 public:
  explicit DlloSource(std::unique_ptr<dllo::Reader> reader) : reader_(std::move(reader)) {}
  std::string_view format() const override { return "dllo"; }
  const v4d::VolumeInfo& info() const override { return reader_->info().volume; }
  uint32_t step_count() const override { return reader_->info().step_count; }

 protected:
  v4d::Status seek_format(uint32_t t) override { return reader_->seek(t); }
  v4d::Status decode_next(v4d::Volume& volume, BrickFrame& frame, bool& tracked) override {
    V4D_ASSIGN_OR_RETURN(const dllo::StepFrame* step, reader_->next());
    V4D_RETURN_IF_ERROR(reader_->reconstruct(volume));
    frame.step = step->step;
    frame.background = reader_->info().background;
    const dllo::Forest& forest = reader_->forest();
    // A key frame or dense step replaces the whole tree: compare voxels instead.
    tracked = step->kind == dllo::StepKind::kDelta;
    // Leaves named in this delta changed; all others kept their voxels.
    std::vector<uint64_t> changed_orders;
    if (tracked) {
      for (const dllo::OctantKey& key : step->changed) {
        if (!forest.contains(key)) continue;
        const dllo::Box b = forest.box(key);
        frame.changed.push_back(VoxelBox{b.origin, b.extent});
        changed_orders.push_back(forest.order(key));
      }
      std::sort(changed_orders.begin(), changed_orders.end());
    }
    for (const auto& [order, leaf] : reader_->leaves()) {
      const dllo::Box b = forest.box(leaf.key);
      const bool changed = !tracked || std::binary_search(changed_orders.begin(), changed_orders.end(), order);
      frame.bricks.push_back({VoxelBox{b.origin, b.extent},
                              leaf.kind == dllo::LeafKind::kHomogeneous ? BrickKind::kHomogeneous : BrickKind::kVoxels,
                              leaf.value, changed});
    }
    return Status();
  }

 private:
  std::unique_ptr<dllo::Reader> reader_;
};

class DenseSource final : public SourceBase {
 public:
  explicit DenseSource(std::unique_ptr<v4d::VolumeSequence> sequence) : sequence_(std::move(sequence)) {}
  std::string_view format() const override { return "dense"; }
  const v4d::VolumeInfo& info() const override { return sequence_->info(); }
  uint32_t step_count() const override { return sequence_->step_count(); }

 protected:
  v4d::Status seek_format(uint32_t t) override {
    if (t >= step_count()) return Status(ErrorCode::kNotFound, "step " + std::to_string(t) + " is past the end");
    next_ = t;
    return Status();
  }
  v4d::Status decode_next(v4d::Volume& volume, BrickFrame& frame, bool& tracked) override {
    if (next_ >= step_count()) return Status(ErrorCode::kNotFound, "no more steps");
    V4D_RETURN_IF_ERROR(sequence_->read_step(next_, volume));
    frame.step = next_++;
    frame.bricks.push_back({VoxelBox{{0, 0, 0}, volume.dims()}, BrickKind::kVoxels, 0, true});
    tracked = false;
    return Status();
  }

 private:
  std::unique_ptr<v4d::VolumeSequence> sequence_;
  uint32_t next_ = 0;
};

}  // namespace

std::unique_ptr<BrickSource> mvd_brick_source(std::unique_ptr<mvd::Reader> reader) {
  return std::make_unique<MvdSource>(std::move(reader));
}
std::unique_ptr<BrickSource> dllo_brick_source(std::unique_ptr<dllo::Reader> reader) {
  return std::make_unique<DlloSource>(std::move(reader));
}
std::unique_ptr<BrickSource> dense_brick_source(std::unique_ptr<v4d::VolumeSequence> sequence) {
  return std::make_unique<DenseSource>(std::move(sequence));
}

v4d::Result<std::unique_ptr<BrickSource>> open_brick_source(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(ErrorCode::kIoError, "cannot open " + path.string());
  char magic[4] = {};
  in.read(magic, 4);
  if (std::memcmp(magic, "\x89MVD", 4) == 0) {
    V4D_ASSIGN_OR_RETURN(auto reader, mvd::Reader::open(path));
    return mvd_brick_source(std::move(reader));
  }
  if (std::memcmp(magic, "\x89" "DLO", 4) == 0) {
    V4D_ASSIGN_OR_RETURN(auto reader, dllo::Reader::open(path));
    return dllo_brick_source(std::move(reader));
  }
  return Status(ErrorCode::kUnsupported, path.string() + " is neither an MVD nor a DLLO file");
}

std::vector<VoxelBox> changed_regions(const v4d::Volume& a, const v4d::Volume& b, uint32_t edge) {
  const VoxelBox whole{{0, 0, 0}, b.dims()};
  if (a.dims() != b.dims() || a.type() != b.type()) return {whole};
  return refine_changes(a, b, {whole}, edge);
}

}  // namespace render
