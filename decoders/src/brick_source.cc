#include "render/brick_source.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <optional>
#include <span>
#include <system_error>
#include <thread>

#include "v4d/thread_pool.h"

namespace render {
namespace {

using v4d::ErrorCode;
using v4d::Status;

// Whether n bytes at a and b differ. The rows compared here are mostly a piece's 8 voxels (8 to
// 32 bytes): compared inline, 8 bytes at a time, where a call to memcmp per row cost 3 % of a
// later 4D frame's CPU time. Long runs (whole slices) go to memcmp.
inline bool bytes_differ(const uint8_t* a, const uint8_t* b, size_t n) {
  if (n > 64) return std::memcmp(a, b, n) != 0;
  uint64_t diff = 0;
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    diff |= x ^ y;
  }
  for (; i < n; ++i) diff |= uint64_t{a[i]} ^ b[i];
  return diff != 0;
}

// Whether one voxel of vs bytes (1, 2 or 4) differs: fixed-size compares, inlined.
inline bool voxel_differs(const uint8_t* a, const uint8_t* b, size_t vs) {
  switch (vs) {
    case 1: return *a != *b;
    case 2: return std::memcmp(a, b, 2) != 0;
    case 4: return std::memcmp(a, b, 4) != 0;
    default: return std::memcmp(a, b, vs) != 0;
  }
}

// The smallest box holding every voxel of `box` where a and b differ; extent 0 when none does.
// Tight boxes matter to reuse: a renderer grows each changed box by its stencil reach, and a
// whole 8³ piece grown so spills into the render blocks on every side of it. Each bound is found
// by scanning rows from its own side and stopping at the first that differs, so a piece that
// changed everywhere (noise) costs a few rows, not all of them.
VoxelBox differing_bounds(const v4d::Volume& a, const v4d::Volume& b, const VoxelBox& box) {
  const size_t vs = v4d::voxel_size(b.type());
  const size_t row_bytes = size_t{box.extent.x} * vs;
  const auto row = [&](const v4d::Volume& v, uint32_t y, uint32_t z) {
    return v.bytes().data() + static_cast<size_t>(v.index(box.origin.x, y, z)) * vs;
  };
  const auto differs = [&](uint32_t y, uint32_t z) { return bytes_differ(row(a, y, z), row(b, y, z), row_bytes); };
  const uint32_t y0 = box.origin.y, y1 = box.origin.y + box.extent.y, z0 = box.origin.z, z1 = box.origin.z + box.extent.z;
  // z: the first and the last slice with a differing row.
  uint32_t zlo = z1, zhi = z0;
  for (uint32_t z = z0; z < z1 && zlo == z1; ++z)
    for (uint32_t y = y0; y < y1; ++y)
      if (differs(y, z)) {
        zlo = z;
        break;
      }
  if (zlo == z1) return VoxelBox{box.origin, {0, 0, 0}};
  for (uint32_t z = z1; z-- > zlo && zhi == z0;)
    for (uint32_t y = y0; y < y1; ++y)
      if (differs(y, z)) {
        zhi = z;
        break;
      }
  zhi = std::max(zhi, zlo);
  // y: likewise, over those slices.
  const auto any_in_row_y = [&](uint32_t y) {
    for (uint32_t z = zlo; z <= zhi; ++z)
      if (differs(y, z)) return true;
    return false;
  };
  uint32_t ylo = y0, yhi = y1 - 1;
  while (!any_in_row_y(ylo)) ++ylo;
  while (!any_in_row_y(yhi)) --yhi;
  // x: the first and last differing voxel of the rows between, until they span the piece.
  uint32_t xlo = box.extent.x, xhi = 0;
  for (uint32_t z = zlo; z <= zhi; ++z)
    for (uint32_t y = ylo; y <= yhi && (xlo > 0 || xhi + 1 < box.extent.x); ++y) {
      const uint8_t* pa = row(a, y, z);
      const uint8_t* pb = row(b, y, z);
      for (uint32_t x = 0; x < xlo; ++x)
        if (voxel_differs(pa + x * vs, pb + x * vs, vs)) {
          xlo = x;
          break;
        }
      for (uint32_t x = box.extent.x; x-- > xhi + 1;)
        if (voxel_differs(pa + x * vs, pb + x * vs, vs)) {
          xhi = x;
          break;
        }
    }
  xhi = std::max(xhi, xlo);
  return VoxelBox{{box.origin.x + xlo, ylo, zlo}, {xhi - xlo + 1, yhi - ylo + 1, zhi - zlo + 1}};
}

// The pieces (cubes of `edge` voxels on each box's own grid, clipped to it) of `boxes` where a
// and b differ, each shrunk to the voxels that differ. A row of pieces along x whose voxels are
// all the same in both is skipped after comparing its rows whole: one comparison per slice where
// the box spans the volume's width (its rows lie side by side in memory), as at a GOV boundary,
// where the whole volume is compared and most of it did not change. Piece by piece, that took
// 64 comparisons of 16 bytes for every unchanged 8³ piece.
std::vector<VoxelBox> refine_changes(const v4d::Volume& a, const v4d::Volume& b, const std::vector<VoxelBox>& boxes,
                                     uint32_t edge = 8) {
  std::vector<VoxelBox> out;
  const size_t vs = v4d::voxel_size(b.type());
  for (const VoxelBox& box : boxes) {
    const v4d::Dims o = box.origin, e = box.extent;
    const size_t row_bytes = size_t{e.x} * vs;
    const bool whole_rows = o.x == 0 && e.x == b.dims().x;
    const auto same_rows = [&](uint32_t y0, uint32_t y1, uint32_t z) {
      const auto at = [&](const v4d::Volume& v, uint32_t y) { return v.bytes().data() + static_cast<size_t>(v.index(o.x, y, z)) * vs; };
      if (whole_rows) return !bytes_differ(at(a, y0), at(b, y0), (y1 - y0) * row_bytes);
      for (uint32_t y = y0; y < y1; ++y)
        if (bytes_differ(at(a, y), at(b, y), row_bytes)) return false;
      return true;
    };
    for (uint32_t z = o.z; z < o.z + e.z; z += edge)
      for (uint32_t y = o.y; y < o.y + e.y; y += edge) {
        const uint32_t y1 = std::min(y + edge, o.y + e.y), z1 = std::min(z + edge, o.z + e.z);
        bool same = true;
        for (uint32_t zz = z; zz < z1 && same; ++zz) same = same_rows(y, y1, zz);
        if (same) continue;
        for (uint32_t x = o.x; x < o.x + e.x; x += edge) {
          const VoxelBox piece{{x, y, z}, {std::min(edge, o.x + e.x - x), std::min(edge, o.y + e.y - y), std::min(edge, o.z + e.z - z)}};
          const VoxelBox bounds = differing_bounds(a, b, piece);
          if (bounds.extent.x != 0) out.push_back(bounds);
        }
      }
  }
  return out;
}

// Calls f(x, y, z) for every cell of a grid of `edge` voxels per axis (from the origin) that
// holds a voxel of `box`; nothing for an empty box.
template <class F>
void for_each_cell_meeting(const VoxelBox& box, v4d::Dims edge, F&& f) {
  if (box.extent.voxel_count() == 0) return;
  for (uint32_t z = box.origin.z / edge.z; z <= (box.origin.z + box.extent.z - 1) / edge.z; ++z)
    for (uint32_t y = box.origin.y / edge.y; y <= (box.origin.y + box.extent.y - 1) / edge.y; ++y)
      for (uint32_t x = box.origin.x / edge.x; x <= (box.origin.x + box.extent.x - 1) / edge.x; ++x) f(x, y, z);
}

// Whether a reader that reads on from a step like `f` into the next GOV is likely to decode that
// GOV's first step at about the cost of `f`: MVD carries over the KeyBlocks that repeat across
// the boundary (mvd::StepFrame::content), DLLO a key frame's leaves that repeat the tree's
// (dllo::StepFrame::compared), which on a series where a step changes at most half of its
// blocks or leaves are most of them.
bool reads_on_cheaply(const mvd::StepFrame& f) {
  size_t changed = 0, held = 0;
  for (size_t i = 0; i < f.changed.size(); ++i) {
    changed += f.changed[i];
    held += f.content[i] != mvd::kEmptyContent;
  }
  return 2 * changed <= held;
}
bool reads_on_cheaply(const dllo::StepFrame& f) {
  const bool compared = f.kind == dllo::StepKind::kDelta || f.compared;  // else every leaf is listed
  return compared && 2 * f.changed.size() <= f.leaves;
}

// A format reader's next() and seek(), with the first step of each group of volumes (an MVD
// GOV's first step, a DLLO key frame: several ordinary steps' worth of decoding) decoded ahead of
// the next() that returns it. Reader: mvd::Reader or dllo::Reader.
//
// With a second reader of the same file (`spare`), a thread of its own decodes the next GOV's
// first step once a step of the GOV before it is returned, and next() takes that reader over
// there (the current one becomes the spare). Decoded on the playback's decode thread instead, one
// step ahead (prefetch()), such a step outlasted the render beside it and playback waited for it
// with one core idle: 11–19 ms of the later steps of a 32-step vessels playback, all at GOV
// starts. Without a spare, prefetch() does that. But where the reader can read on into the next
// GOV cheaply (reads_on_cheaply, judged by the last step it read on to), the look-ahead's
// decode from scratch would only take CPU time from the render: prefetch() does it then too.
template <class Reader, class StepFrame>
class PrefetchingReader {
 public:
  // reader: the source's, which next() may swap with the spare (the source reads it only on the
  // thread that calls next()).
  PrefetchingReader(std::unique_ptr<Reader>& reader, std::unique_ptr<Reader> spare) : reader_(reader), spare_(std::move(spare)) {}
  ~PrefetchingReader() { drop_lookahead(); }
  PrefetchingReader(const PrefetchingReader&) = delete;
  PrefetchingReader& operator=(const PrefetchingReader&) = delete;

  void prefetch() {
    if (lookahead_ && lookahead_step_ == next_step_) return;  // decoded beside
    if (!prefetched_ && next_step_ < reader_->info().step_count && begins_gov(next_step_)) prefetched_ = reader_->next();
  }
  v4d::Status seek(uint32_t t) {
    drop_lookahead();
    prefetched_.reset();
    read_on_ = false;
    next_step_ = UINT32_MAX;  // unknown until the seek succeeds
    V4D_RETURN_IF_ERROR(reader_->seek(t));
    next_step_ = t;
    return Status();
  }
  v4d::Result<const StepFrame*> next() {
    std::optional<v4d::Result<const StepFrame*>> decoded;
    swapped_ = false;
    if (lookahead_ && lookahead_step_ == next_step_) {
      lookahead_->join();
      lookahead_.reset();
      // A failed look-ahead (a damaged GOV) leaves the current reader to meet the same error.
      if (lookahead_result_->ok()) {
        std::swap(reader_, spare_);
        decoded = std::move(*lookahead_result_);
        swapped_ = true;
      }
      lookahead_result_.reset();
    }
    if (!decoded) decoded = prefetched_ ? std::move(*prefetched_) : reader_->next();
    prefetched_.reset();
    next_step_ = decoded->ok() ? (**decoded)->step + 1 : UINT32_MAX;
    if (decoded->ok()) {
      if (read_on_ && !swapped_) cheap_gov_starts_ = reads_on_cheaply(***decoded);
      read_on_ = true;
      if (!cheap_gov_starts_) start_lookahead();
    } else {
      read_on_ = false;
    }
    return std::move(*decoded);
  }
  // Whether the last next() returned the look-ahead's decode: its reader's first step since a
  // seek, whose changed flags compare with no step before it.
  bool swapped() const { return swapped_; }

 private:
  bool begins_gov(uint32_t step) const {
    const auto& govs = reader_->info().govs;
    return std::any_of(govs.begin(), govs.end(), [&](const auto& g) { return g.first_step == step; });
  }
  // Starts decoding, on the spare, the first step of the first GOV after the step next() returned
  // last (when there is one and it is not being decoded already).
  void start_lookahead() {
    if (!spare_ || lookahead_) return;
    uint32_t target = UINT32_MAX;
    for (const auto& g : reader_->info().govs) {
      if (g.first_step >= next_step_ && g.first_step > 0 && g.first_step < target) target = g.first_step;
    }
    if (target == UINT32_MAX || target == next_step_) return;  // none, or next() decodes it now
    lookahead_step_ = target;
    Reader* spare = spare_.get();
    try {
      lookahead_.emplace([this, spare, target] {
        // Its decode stays on this thread (thread_pool.h: a decode that took the pool's workers
        // would leave the render's parallel_for to run on one thread).
        v4d::SerialOnThisThread serial;
        const v4d::Status seeked = spare->seek(target);
        lookahead_result_ = seeked.ok() ? spare->next() : v4d::Result<const StepFrame*>(seeked);
      });
    } catch (const std::system_error&) {  // no thread to be had: prefetch() decodes it
      lookahead_.reset();
    }
  }
  void drop_lookahead() {
    if (!lookahead_) return;
    lookahead_->join();
    lookahead_.reset();
    lookahead_result_.reset();
  }

  std::unique_ptr<Reader>& reader_;
  std::unique_ptr<Reader> spare_;
  uint32_t next_step_ = 0;  // the step next() decodes (UINT32_MAX: unknown, after an error)
  std::optional<v4d::Result<const StepFrame*>> prefetched_;  // the reader's decode of it
  bool swapped_ = false;
  bool read_on_ = false;  // reader_ returned the step before next_step_, and nothing came between
  // What the last step that reader_ read on to says of the next GOV start (none yet: cheap, until
  // the second step read says otherwise).
  bool cheap_gov_starts_ = true;
  // The look-ahead: its thread, the step it decodes on the spare and, once joined, its result.
  std::optional<std::thread> lookahead_;
  uint32_t lookahead_step_ = UINT32_MAX;
  std::optional<v4d::Result<const StepFrame*>> lookahead_result_;
};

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
    if (!have_previous_ || !compares_steps()) {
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
  // false: every frame is all_changed (no regions found, none compared).
  virtual bool compares_steps() const { return true; }
  // During decode_next: the frame returned last, if the one before it was returned too (so its
  // `changed` says where the two differ, unless all_changed).
  const BrickFrame* last_frame() const { return have_previous_ ? &frames_[last_] : nullptr; }

 private:
  v4d::Volume volumes_[2];
  BrickFrame frames_[2];
  int last_ = 0;  // the buffers of the frame last returned
  bool have_previous_ = false;
};

class MvdSource final : public SourceBase {
 public:
  MvdSource(std::unique_ptr<mvd::Reader> reader, std::unique_ptr<mvd::Reader> spare)
      : reader_(std::move(reader)), info_(reader_->info()), steps_(reader_, std::move(spare)) {}
  std::string_view format() const override { return "mvd"; }
  // The file's, kept here: reader_ changes places with the look-ahead's reader (PrefetchingReader).
  const v4d::VolumeInfo& info() const override { return info_.volume; }
  uint32_t step_count() const override { return info_.step_count; }
  void prefetch() override { steps_.prefetch(); }

 protected:
  v4d::Status seek_format(uint32_t t) override { return steps_.seek(t); }
  v4d::Status decode_next(v4d::Volume& volume, BrickFrame& frame, bool& tracked) override {
    V4D_ASSIGN_OR_RETURN(const mvd::StepFrame* step, steps_.next());
    // The reader's changed flags compare with the step returned before, unless this step is the
    // look-ahead's, whose reader returned none before it.
    tracked = !steps_.swapped();
    // The source decodes into its two volumes in turn: `volume` holds the step before last,
    // whose content is kept, so that only the blocks whose content differs since are rewritten.
    Held* slot = nullptr;
    for (Held& h : held_) {
      if (h.volume == &volume) slot = &h;
    }
    const bool have = slot != nullptr;
    if (!slot) slot = held_[0].volume ? &held_[1] : &held_[0];
    Held& held = *slot;
    held.volume = nullptr;  // until the reconstruct below succeeds
    std::span<const uint64_t> over = held.content;
    // The step after the look-ahead's goes into the volume of the step before that one, where
    // no content id of the look-ahead's GOV, decoded from scratch, was held: reconstruct_over
    // would rewrite every block (1.5 ms at 256×256×128). But where the look-ahead's step was
    // compared with that volume (its frame's changed regions), the blocks that meet no region
    // and that this step did not change hold this step's voxels already: a content table that
    // says so (as_held) has only the others rewritten.
    if (have && tracked && last_untracked_) {
      if (const BrickFrame* start = last_frame(); start && !start->all_changed) {
        as_held(start->changed, held.content, *step, as_held_);
        over = as_held_;
      }
    }
    V4D_RETURN_IF_ERROR(have ? reader_->reconstruct_over(volume, over) : reader_->reconstruct(volume));
    held.volume = &volume;
    held.content.assign(step->content.begin(), step->content.end());
    last_untracked_ = !tracked;
    frame.step = step->step;
    frame.background = 0;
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
  // The content table, in `step`'s ids, of a volume whose content table was `held` and which
  // differs from the step before `step` only within `changed` (voxel boxes): step's id where the
  // two tables agree, or where the block meets no box and step did not change it; another id
  // for the rest.
  void as_held(const std::vector<VoxelBox>& changed, std::span<const uint64_t> held, const mvd::StepFrame& step,
               std::vector<uint64_t>& out) {
    const v4d::Dims b = info_.block, d = info_.volume.dims;
    const v4d::Dims grid{(d.x + b.x - 1) / b.x, (d.y + b.y - 1) / b.y, (d.z + b.z - 1) / b.z};
    rewrite_.assign(step.changed.begin(), step.changed.end());
    for (const VoxelBox& box : changed) {
      for_each_cell_meeting(box, b, [&](uint32_t x, uint32_t y, uint32_t z) { rewrite_[(uint64_t{z} * grid.y + y) * grid.x + x] = 1; });
    }
    out.assign(step.content.begin(), step.content.end());
    for (uint64_t loc = 0; loc < out.size(); ++loc) {
      if (rewrite_[loc] && (held.size() != out.size() || held[loc] != out[loc])) out[loc] ^= 1;
    }
  }

  // What each of SourceBase's volumes holds: the step reconstructed into it last.
  struct Held {
    const v4d::Volume* volume = nullptr;
    std::vector<uint64_t> content;
  };
  std::unique_ptr<mvd::Reader> reader_;
  const mvd::FileInfo info_;
  PrefetchingReader<mvd::Reader, mvd::StepFrame> steps_;
  bool last_untracked_ = false;  // the last step's changed flags compared with no step before it
  Held held_[2];
  std::vector<uint64_t> as_held_;  // as_held's, kept for its memory
  std::vector<uint8_t> rewrite_;
};

class DlloSource final : public SourceBase {
 public:
  DlloSource(std::unique_ptr<dllo::Reader> reader, std::unique_ptr<dllo::Reader> spare)
      : reader_(std::move(reader)), info_(reader_->info()), steps_(reader_, std::move(spare)) {}
  std::string_view format() const override { return "dllo"; }
  // The file's, kept here: reader_ changes places with the look-ahead's reader (PrefetchingReader).
  const v4d::VolumeInfo& info() const override { return info_.volume; }
  uint32_t step_count() const override { return info_.step_count; }
  void prefetch() override { steps_.prefetch(); }

 protected:
  v4d::Status seek_format(uint32_t t) override {
    forget();
    return steps_.seek(t);
  }
  v4d::Status decode_next(v4d::Volume& volume, BrickFrame& frame, bool& tracked) override {
    auto decoded = steps_.next();
    if (!decoded.ok()) {
      forget();
      return decoded.status();
    }
    const dllo::StepFrame* step = *decoded;
    // The source decodes into its two volumes in turn: `volume` holds the step before last. When
    // that step and the two after it are one chain of deltas, only the octants the last two
    // changed are rewritten. After a key frame, where the key frame differs from the step before
    // it is what comparing their voxels found (its frame's changed regions): the nodes of the
    // deepest level that meet those regions are rewritten, with this delta's octants: on the
    // 32-step vessels 32–262 nodes and 0.16 ms, where painting the whole volume takes 1.5–1.9 ms.
    // A key frame read on to lists only where it differs from the step before, as a dLLO does.
    const bool delta = step->kind == dllo::StepKind::kDelta || step->compared;
    bool over = false;
    if (delta && held_ == &volume) {
      if (previous_delta_) {
        since_.assign(previous_changed_.begin(), previous_changed_.end());
        over = true;
      } else if (const BrickFrame* key = last_frame(); key && !key->all_changed) {
        over = nodes_meeting(reader_->forest(), key->changed, since_);
      }
    }
    if (over) since_.insert(since_.end(), step->changed.begin(), step->changed.end());
    held_ = nullptr;  // until the reconstruct below succeeds
    if (auto status = over ? reader_->reconstruct_over(volume, since_) : reader_->reconstruct(volume); !status.ok()) {
      forget();
      return status;
    }
    held_ = last_volume_;  // the other volume still holds the step decoded before this one
    last_volume_ = &volume;
    previous_delta_ = delta;
    previous_changed_.assign(step->changed.begin(), step->changed.end());
    frame.step = step->step;
    frame.background = reader_->info().background;
    const dllo::Forest& forest = reader_->forest();
    // A key frame (not read on to) or dense step replaces the whole tree: compare voxels instead.
    tracked = delta;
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
  void forget() { held_ = last_volume_ = nullptr, previous_delta_ = false; }

  // The nodes of the forest's deepest level that meet `boxes`, each once, into `nodes`; false
  // (nodes unspecified) when the boxes hold more than half the volume's voxels, where rewriting
  // all of it costs no more. Several 8³ regions can lie in one node (16³ by default).
  static bool nodes_meeting(const dllo::Forest& forest, const std::vector<VoxelBox>& boxes, std::vector<dllo::OctantKey>& nodes) {
    uint64_t voxels = 0;
    for (const VoxelBox& b : boxes) voxels += b.extent.voxel_count();
    if (voxels > forest.dims().voxel_count() / 2) return false;
    nodes.clear();
    const uint8_t depth = forest.max_depth();
    const uint32_t edge = forest.edge(depth), root_edge = forest.root_edge();
    const v4d::Dims grid = forest.root_grid();
    for (const VoxelBox& b : boxes) {
      for_each_cell_meeting(b, {edge, edge, edge}, [&](uint32_t x, uint32_t y, uint32_t z) {
        const uint32_t vx = x * edge, vy = y * edge, vz = z * edge;
        const uint32_t root = vx / root_edge + grid.x * (vy / root_edge + grid.y * (vz / root_edge));
        nodes.push_back({root, depth, (vx % root_edge) / edge, (vy % root_edge) / edge, (vz % root_edge) / edge});
      });
    }
    const auto before = [&](const dllo::OctantKey& a, const dllo::OctantKey& b) { return forest.order(a) < forest.order(b); };
    std::sort(nodes.begin(), nodes.end(), before);
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    return true;
  }

  std::unique_ptr<dllo::Reader> reader_;
  const dllo::FileInfo info_;
  PrefetchingReader<dllo::Reader, dllo::StepFrame> steps_;
  // The volume the next decode should go into, when it holds the step before the last one
  // decoded (held_), and the last decode's volume, whether it was a delta and what it changed.
  const v4d::Volume* held_ = nullptr;
  const v4d::Volume* last_volume_ = nullptr;
  bool previous_delta_ = false;
  std::vector<dllo::OctantKey> previous_changed_, since_;
};

class DenseSource final : public SourceBase {
 public:
  DenseSource(std::unique_ptr<v4d::VolumeSequence> sequence, bool compare_steps)
      : sequence_(std::move(sequence)), compare_steps_(compare_steps) {}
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
  bool compares_steps() const override { return compare_steps_; }

 private:
  std::unique_ptr<v4d::VolumeSequence> sequence_;
  bool compare_steps_;
  uint32_t next_ = 0;
};

}  // namespace

std::unique_ptr<BrickSource> mvd_brick_source(std::unique_ptr<mvd::Reader> reader, std::unique_ptr<mvd::Reader> lookahead) {
  return std::make_unique<MvdSource>(std::move(reader), std::move(lookahead));
}
std::unique_ptr<BrickSource> dllo_brick_source(std::unique_ptr<dllo::Reader> reader, std::unique_ptr<dllo::Reader> lookahead) {
  return std::make_unique<DlloSource>(std::move(reader), std::move(lookahead));
}
std::unique_ptr<BrickSource> dense_brick_source(std::unique_ptr<v4d::VolumeSequence> sequence, bool compare_steps) {
  return std::make_unique<DenseSource>(std::move(sequence), compare_steps);
}

v4d::Result<std::unique_ptr<BrickSource>> open_brick_source(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(ErrorCode::kIoError, "cannot open " + path.string());
  char magic[4] = {};
  in.read(magic, 4);
  if (std::memcmp(magic, "\x89MVD", 4) == 0) {
    V4D_ASSIGN_OR_RETURN(auto reader, mvd::Reader::open(path));
    auto lookahead = mvd::Reader::open(path);  // none: GOV starts are decoded one step ahead
    return mvd_brick_source(std::move(reader), lookahead.ok() ? std::move(*lookahead) : nullptr);
  }
  if (std::memcmp(magic, "\x89" "DLO", 4) == 0) {
    V4D_ASSIGN_OR_RETURN(auto reader, dllo::Reader::open(path));
    auto lookahead = dllo::Reader::open(path);
    return dllo_brick_source(std::move(reader), lookahead.ok() ? std::move(*lookahead) : nullptr);
  }
  return Status(ErrorCode::kUnsupported, path.string() + " is neither an MVD nor a DLLO file");
}

std::vector<VoxelBox> changed_regions(const v4d::Volume& a, const v4d::Volume& b, uint32_t edge) {
  const VoxelBox whole{{0, 0, 0}, b.dims()};
  if (a.dims() != b.dims() || a.type() != b.type()) return {whole};
  return refine_changes(a, b, {whole}, edge);
}

}  // namespace render
