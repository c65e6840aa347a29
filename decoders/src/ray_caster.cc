#include "render/ray_caster.h"

#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include "block_walk.h"
#include "cell_grid.h"
#include "dirty_region.h"
#include "fused_march.h"
#include "gradient_volume.h"
#include "packet_march.h"
#include "ray_march.h"
#include "tf_table.h"
#include "v4d/volume_sequence.h"

namespace render {
namespace {

using internal::BlockLattice;
using internal::BlockWalk;
using internal::CellGrid;
using internal::DirtyRegion;
using internal::footprint;
using internal::MarchContext;
using internal::MarchCounters;
using internal::Marcher;
using internal::Partial;
using internal::TfTable;
using internal::walk_resumes_at;
using v4d::ErrorCode;
using v4d::Status;

// Pixels go to the threads in square tiles: 32 on a side for rays marched whole; 16 for the
// block-wise renderer, whose tiles also hold its kept lists. A later 4D frame casts again a few
// clusters of pixels, in 4 to 33 of the 256 tiles of 32 at 512×512 (one thread rendered alone
// where there were 4), and its tiles of 16 share them out better: later renders 8–10 % faster on
// the vessels. Whole-ray frames are 6 % slower in tiles of 16.
constexpr uint32_t kTile = 32, kKeptTile = 16;

uint32_t tile_count(const Camera& camera, uint32_t edge) { return ((camera.width + edge - 1) / edge) * ((camera.height + edge - 1) / edge); }

// The tables a render looks the TF and the specular term up in. They depend only on the TF and
// the sample distance, so a frame with the settings of the frame before takes its tables: building
// them (4,096 TF entries, 1,025 powers) took about 0.1 ms a frame, 1–2 % of a later 4D step.
struct Lookups {
  Lookups(const TransferFunction& transfer, double exponent) : tf(transfer), opacity_exponent(exponent), table(transfer, exponent) {
    constexpr int32_t kIntervals = MarchContext::kSpecularIntervals;
    specular_pairs.resize(2 * kIntervals);
    for (int32_t i = 0; i <= kIntervals; ++i) {
      const float x_shininess = static_cast<float>(std::pow(double(i) / double(kIntervals), tf.shading.shininess));
      if (i < kIntervals) specular_pairs[2 * i] = x_shininess;
      if (i > 0) specular_pairs[2 * i - 1] = x_shininess;
    }
  }
  TransferFunction tf;
  double opacity_exponent;
  TfTable table;
  std::vector<float> specular_pairs;
};

// Everything fixed for one image.
struct Prepared {
  RayGeometry geometry;
  std::shared_ptr<const Lookups> lookups;
  std::vector<uint8_t> cell_class;
  std::vector<float> cell_value;  // of constant cells
  internal::CellGroups groups;     // runs longer than a cell
  MarchContext ctx;
  float ert = 0.99f;
  std::array<float, 3> background{};
  std::array<float, 2> window{};
};

bool needs_gradients(const RenderSettings& s) {
  return s.mode == RenderMode::kComposite && (s.tf.shading.enabled || !s.tf.gradient_opacity.empty());
}

// Gradients take 16 bytes per voxel: at most a quarter of physical memory, as for volumes.
uint64_t gradient_limit() { return v4d::effective_max_volume_bytes(v4d::ReadOptions{}); }

// J⁻ᵀ of the camera's geometry as the gradient volume stores gradients (world space).
v4d::Result<std::array<float, 9>> gradient_to_world(const RenderSettings& settings, const v4d::VolumeInfo& info) {
  V4D_ASSIGN_OR_RETURN(const RayGeometry g, RayGeometry::make(settings.camera, info));
  std::array<float, 9> m{};
  for (int i = 0; i < 9; ++i) m[i] = static_cast<float>(g.gradient_to_world()[i]);
  return m;
}

// kept: the lookups of an earlier render, taken again where they fit (and replaced where not);
// may be null.
v4d::Result<std::unique_ptr<Prepared>> prepare(const v4d::Volume& volume, const v4d::VolumeInfo& info,
                                               const RenderSettings& settings, const CellGrid& grid,
                                               const internal::GradientVolume* gradients, bool closed_form,
                                               std::shared_ptr<const Lookups>* kept) {
  V4D_RETURN_IF_ERROR(settings.tf.validate());
  if (!(settings.ert_threshold > 0 && settings.ert_threshold <= 1)) {
    return Status(ErrorCode::kInvalidArgument, "render: the ERT threshold must be in (0, 1]");
  }
  if (!(std::isfinite(settings.tau) && settings.tau >= 0)) return Status(ErrorCode::kInvalidArgument, "render: tau must be ≥ 0");
  auto p = std::make_unique<Prepared>();
  V4D_ASSIGN_OR_RETURN(p->geometry, RayGeometry::make(settings.camera, info));
  const TransferFunction& tf = settings.tf;
  const double unit = tf.unit_distance.value_or(p->geometry.min_spacing());
  const double exponent = p->geometry.sample_distance() / unit;
  if (kept && *kept && (*kept)->opacity_exponent == exponent && (*kept)->tf == tf) {
    p->lookups = *kept;
  } else {
    p->lookups = std::make_shared<const Lookups>(tf, exponent);
    if (kept) *kept = p->lookups;
  }
  const TfTable& table = p->lookups->table;
  const uint64_t cells = grid.size();
  p->cell_class.assign(cells, internal::kSampleCell);
  p->cell_value.assign(cells, 0);
  const double tau = closed_form ? settings.tau : 0;
  for (uint64_t i = 0; i < cells; ++i) {
    const float lo = grid.min(i), hi = grid.max(i);
    if (table.transparent(lo, hi)) {
      p->cell_class[i] = internal::kTransparentCell;
    } else if (closed_form && lo == hi && std::isfinite(lo)) {
      p->cell_class[i] = internal::kConstantCell;  // exact: every sample has this value
      p->cell_value[i] = lo;
    } else if (tau > 0 && std::isfinite(lo) && std::isfinite(hi) && grid.variance(i) <= tau) {
      p->cell_class[i] = internal::kConstantCell;  // adaptive: the mean stands for the cell
      p->cell_value[i] = grid.mean(i);
    }
  }
  p->groups.build(p->cell_class, grid.cells());
  MarchContext& c = p->ctx;
  c.voxels = volume.bytes().data();
  c.gradients = gradients && !gradients->empty() ? gradients->data() : nullptr;
  c.dims = volume.dims();
  c.stride_y = c.dims.x;
  c.stride_z = int64_t{c.dims.x} * c.dims.y;
  c.cells = &grid;
  c.cell_class = &p->cell_class;
  c.cell_value = &p->cell_value;
  c.groups = &p->groups;
  c.table = &table;
  c.tf = &tf;
  c.shade = tf.shading.enabled && settings.mode == RenderMode::kComposite;
  c.gradient_opacity = !tf.gradient_opacity.empty() && settings.mode == RenderMode::kComposite;
  if ((c.shade || c.gradient_opacity) && !c.gradients) return Status(ErrorCode::kInternal, "render: gradients were not prepared");
  c.ambient = static_cast<float>(tf.shading.ambient);
  c.diffuse = static_cast<float>(tf.shading.diffuse);
  c.specular = static_cast<float>(tf.shading.specular);
  const auto span = tf.value_span();
  c.flat_epsilon = static_cast<float>(1e-6 * std::max(span[1] - span[0], 1e-30));
  c.specular_pairs = p->lookups->specular_pairs.data();
  p->ert = static_cast<float>(settings.ert_threshold);
  for (int i = 0; i < 3; ++i) p->background[i] = static_cast<float>(settings.background[i]);
  const auto w = tf.mip_window();
  p->window = {static_cast<float>(w[0]), static_cast<float>(w[1])};
  return p;
}

// The displayed pixel of an accumulated ray (spec §5, §6).
void finish_pixel(const Prepared& p, RenderMode mode, const Partial& acc, bool hit, float* out) {
  if (mode == RenderMode::kMip) {
    if (!hit) {
      out[0] = p.background[0], out[1] = p.background[1], out[2] = p.background[2];
    } else {
      const float g = std::clamp((acc.r - p.window[0]) / (p.window[1] - p.window[0]), 0.0f, 1.0f);
      out[0] = out[1] = out[2] = g;
    }
  } else {
    const float t = 1.0f - acc.a;
    out[0] = acc.r + t * p.background[0];
    out[1] = acc.g + t * p.background[1];
    out[2] = acc.b + t * p.background[2];
  }
  out[3] = 1.0f;
}

// Calls tile(x0, y0, x1, y1, index) for every tile of edge × edge pixels on the pool.
template <class Tile>
void for_each_tile(const Camera& camera, uint32_t edge, v4d::ThreadPool& pool, Tile&& tile) {
  const uint32_t tx = (camera.width + edge - 1) / edge;
  pool.parallel_for(tile_count(camera, edge), [&](size_t i) {
    const uint32_t x0 = static_cast<uint32_t>(i % tx) * edge, y0 = static_cast<uint32_t>(i / tx) * edge;
    tile(x0, y0, std::min(x0 + edge, camera.width), std::min(y0 + edge, camera.height), i);
  });
}

void add_counters(RenderStats& stats, const std::vector<MarchCounters>& per_tile) {
  for (const auto& c : per_tile) {
    stats.samples += c.samples;
    stats.shaded_samples += c.shaded;
    stats.closed_form_runs += c.closed_form_runs;
  }
}

Status check_volume(const v4d::Volume& volume, const v4d::VolumeInfo& info) {
  if (volume.dims() != info.dims || volume.type() != info.type) {
    return Status(ErrorCode::kInvalidArgument, "render: the volume does not match its VolumeInfo (dims or voxel type)");
  }
  return Status();
}

bool same_settings(const RenderSettings& a, const RenderSettings& b) {
  return a.camera == b.camera && a.tf == b.tf && a.mode == b.mode && a.ert_threshold == b.ert_threshold &&
         a.background == b.background && a.tau == b.tau;
}

// Every pixel's ray marched whole (no partials): the regular ray-caster, and the block-wise
// renderer's fallback when too much changed for reuse to pay.
void march_whole_image(const Prepared& p, v4d::VoxelType type, const RenderSettings& settings, bool packets, v4d::ThreadPool& pool,
                       v4d::ImageRgbaF& image, std::vector<MarchCounters>& counters) {
  const Camera& camera = settings.camera;
  counters.assign(tile_count(camera, kTile), {});
  v4d::visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    using Packets = internal::PacketMarcher<T>;
    constexpr uint32_t kLanes = Packets::kLanes;
    const Marcher<T> marcher(p.ctx);
    const Packets packet_marcher(marcher);
    const bool use_packets = packets && settings.mode == RenderMode::kComposite && Packets::can_use(p.ctx);
    for_each_tile(camera, kTile, pool, [&](uint32_t x0, uint32_t y0, uint32_t x1, uint32_t y1, size_t t) {
      MarchCounters count;  // local: neighbouring tiles' counters share cache lines
      for (uint32_t y = y0; y < y1; ++y) {
        uint32_t x = x0;
        for (; use_packets && x + kLanes <= x1; x += kLanes) {
          RayGeometry::Ray rays[kLanes];
          const RayGeometry::Ray* lanes[kLanes];
          for (uint32_t l = 0; l < kLanes; ++l) rays[l] = p.geometry.ray(x + l, y), lanes[l] = &rays[l];
          Partial acc[kLanes];
          packet_marcher.composite(lanes, p.ert, acc, count);
          for (uint32_t l = 0; l < kLanes; ++l) {
            finish_pixel(p, settings.mode, acc[l], rays[l].first <= rays[l].last, image.at(x + l, y));
          }
        }
        for (; x < x1; ++x) {
          const RayGeometry::Ray ray = p.geometry.ray(x, y);
          Partial acc = internal::empty_partial(settings.mode);
          if (ray.first <= ray.last) {
            if (settings.mode == RenderMode::kMip) marcher.maximum(ray, ray.first, ray.last, acc, count);
            else marcher.composite(ray, ray.first, ray.last, acc, p.ert, count);
          }
          finish_pixel(p, settings.mode, acc, ray.first <= ray.last, image.at(x, y));
        }
      }
      counters[t] = count;
    });
  });
}

// The partial images a tile keeps between frames: per pixel, the segments of its ray (one per
// render block crossed) that added something.
struct KeptSegment {
  uint32_t ordinal;  // the segment's position along its ray
  int32_t start;     // its first sample (where a walk can resume: Head)
  Partial partial;
};
// A tile's kept lists. Each pixel's list sits in a room of its own in `segments`: a pixel cast
// again rewrites it in place where the new list fits, and moves it to the end where it does not;
// the pixels not cast again are left as they are. A later step of the 32-step vessels touches
// about 50 tiles of some 4,000 segments each (94 KB) and casts again 57 % of their pixels.
// Rebuilt whole per tile and copied back, their lists were copied twice over, some 9 MB a step:
// steps 20–31 on one thread 21.55 → 20.35 ms (MVD), 18.45 → 18.05 ms (DLLO).
struct TileCache {
  std::vector<uint32_t> first;        // per pixel: where its segments begin in `segments`
  std::vector<uint32_t> count;        // per pixel: how many it has
  std::vector<uint32_t> room;         // per pixel: how many fit where they begin
  std::vector<uint32_t> reached;      // per pixel: segments walked (ERT may stop early), | kRayEnded
  std::vector<KeptSegment> segments;  // the pixels' rooms, each list in order of ordinal
  uint32_t begin(uint32_t at) const { return first[at]; }
  uint32_t end(uint32_t at) const { return first[at] + count[at]; }
  // Empties the lists of a tile of `pixels` (keeping their memory).
  void reset(uint32_t pixels) {
    first.assign(pixels, 0), count.assign(pixels, 0), room.assign(pixels, 0), reached.assign(pixels, 0);
    segments.clear();
  }
  // Sets the list of pixel `at`: in its room where it fits, else in a new one at the end.
  void store(uint32_t at, const KeptSegment* list, uint32_t n, uint32_t reach) {
    if (n > room[at]) {
      first[at] = static_cast<uint32_t>(segments.size());
      room[at] = n;
      segments.insert(segments.end(), list, list + n);
    } else {
      std::copy(list, list + n, segments.begin() + first[at]);
    }
    count[at] = n;
    reached[at] = reach;
  }
  // Where the rooms left empty hold more than the lists, the lists are moved together, into
  // `spare`'s memory (which takes the old in exchange): a tile's memory stays within twice its
  // lists.
  void compact(std::vector<KeptSegment>& spare) {
    uint64_t live = 0;
    for (uint32_t n : count) live += n;
    if (segments.size() <= 2 * live) return;
    spare.clear();
    spare.reserve(live);
    for (size_t at = 0; at < first.size(); ++at) {
      const uint32_t from = first[at];
      first[at] = static_cast<uint32_t>(spare.size());
      room[at] = count[at];
      spare.insert(spare.end(), segments.begin() + from, segments.begin() + from + count[at]);
    }
    std::swap(segments, spare);
  }
};
// Where a one-ray cast and a packet's lanes put their new segments before they are stored in the
// tile's lists: one per tile being rendered at a time, so about one per thread, reused from tile
// to tile and frame to frame, so that no cast allocates.
constexpr uint32_t kPacketLanes = 4;
struct TileScratch {
  std::vector<KeptSegment> out;  // a one-ray cast's new segments; compact()'s spare memory
  std::vector<KeptSegment> lane_out[kPacketLanes];
};
class TileScratchPool {
 public:
  std::unique_ptr<TileScratch> take() {
    std::lock_guard lock(mutex_);
    if (free_.empty()) return std::make_unique<TileScratch>();
    auto scratch = std::move(free_.back());
    free_.pop_back();
    return scratch;
  }
  void give(std::unique_ptr<TileScratch> scratch) {
    std::lock_guard lock(mutex_);
    free_.push_back(std::move(scratch));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<TileScratch>> free_;
};

// In TileCache::reached: the ray was walked to its end (not stopped by ERT), so that its kept
// segments past the last one that can change are all there is (the tail, PacketSegments).
constexpr uint32_t kRayEnded = 1u << 31;
constexpr uint32_t reached_segments(uint32_t reached) { return reached & ~kRayEnded; }
constexpr uint32_t reached_value(uint32_t segments, bool ended) { return segments | (ended ? kRayEnded : 0); }

// The voxels, their type and geometry: what the kept grid and gradients were computed from.
struct VolumeShape {
  v4d::Dims dims{0, 0, 0};
  v4d::VoxelType type = v4d::VoxelType::kU8;
  v4d::Affine affine{};
  friend bool operator==(const VolumeShape&, const VolumeShape&) = default;
};
VolumeShape shape_of(const BrickFrame& frame) { return {frame.volume->dims(), frame.volume->type(), frame.info->voxel_to_world}; }

// The part of a frame announced by expect_next that decides whether the frame before keeps partials.
struct NextFrame {
  bool all_changed;
  VolumeShape shape;
  std::vector<VoxelBox> changed;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// The block-wise renderer with partial-image reuse.

struct RayCaster::State {
  RayCasterOptions options;
  RenderStats stats;
  bool valid = false;           // grid and gradients belong to `settings` and `shape`
  bool partials_valid = false;  // and so do the kept partials
  bool gradients_valid = false;
  RenderSettings settings;
  VolumeShape shape;
  CellGrid grid;
  internal::GradientVolume gradients;
  std::shared_ptr<const Lookups> lookups;  // the last render's (prepare)
  v4d::ImageRgbaF image;
  // The last frame's class and closed-form value of every cell: a cell whose either changed
  // treats its samples otherwise, and its segments are composited again.
  std::vector<uint8_t> kept_class;
  std::vector<float> kept_value;
  // A frame's dirty regions and changed cells: kept so that a frame allocates (and faults in) no
  // new memory for them.
  DirtyRegion dirty;
  std::vector<uint8_t> cells_changed;
  std::vector<int32_t> first_sample, last_sample;  // per pixel (DirtyRegion::mark_pixels)
  // Per pixel: whether it is cast again, and the pixels of dirty blocks (the reuse test).
  std::vector<uint8_t> dirty_pixel, block_pixel;

  // What the frame after the next one changes (expect_next), for that frame only.
  std::optional<NextFrame> next;

  std::vector<TileCache> tiles;
  // Per tile, the rays of its pixels, from the first frame that casts a pixel of it again: a
  // later 4D frame casts again the pixels of a few tiles, mostly those it cast the frame before,
  // and a ray costs about 60 ns to set up (4 % of a later vessels frame).
  std::vector<std::vector<RayGeometry::Ray>> tile_rays;
  TileScratchPool scratch;

  // Remembers what the grid and gradients now describe.
  void keep(const RenderSettings& s, const BrickFrame& frame) {
    settings = s;
    settings.pool = nullptr;
    shape = shape_of(frame);
    valid = true;
  }
};

RayCaster::RayCaster(const RayCasterOptions& options) : state_(std::make_unique<State>()) { state_->options = options; }
RayCaster::~RayCaster() = default;
const RenderStats& RayCaster::last_stats() const { return state_->stats; }
void RayCaster::reset() {
  state_->valid = false;
  state_->next.reset();
}
bool RayCaster::wants_lookahead() const { return state_->options.partials && state_->options.reuse; }
void RayCaster::expect_next(const BrickFrame& next) {
  if (!next.volume || !next.info) return;
  state_->next = NextFrame{next.all_changed, shape_of(next), next.changed};
}

namespace {

// A pixel's tail: once its ray has passed the last sample that can meet a dirty region
// (DirtyRegion::mark_pixels' last_sample), every later segment is kept, and if the last frame
// walked the ray to its end, the kept segments left in its list are all that those composite:
// the others added nothing. They are closed from the list as they stand, in order, without
// walking the blocks in between: the same operations on the same partials as walking them.
// In a later 4D frame about half of the segments a dirty pixel walks lie past its last dirty one.
struct Tail {
  int32_t from = std::numeric_limits<int32_t>::max();  // segments that start here or later are clean
  bool ended = false;                                  // the last frame walked the ray to its end
  bool applies(int32_t n, uint32_t ordinal, uint32_t old_segments) const { return ended && n >= from && ordinal < old_segments; }
};

// A pixel's head: the segments that end before the first sample that can meet a dirty region
// (DirtyRegion::mark_pixels' first_sample) are clean. The kept segments among them are closed
// from the list as they stand, in order, and the block walk starts at the last kept segment
// that begins at or before that sample, where walk_resumes_at says a fresh walk gives the
// segments the whole walk gives. Those before it added nothing. In a later 4D frame about four
// in five of the segments a dirty pixel walked before its tail lay before its first dirty one.
struct Head {
  uint32_t kept_end = 0;                            // the kept segments before the resumed one end here
  int32_t resume = std::numeric_limits<int32_t>::min();  // where the walk starts (none: the ray's first sample)
  uint32_t ordinal = 0;                             // the resumed segment's ordinal
  bool applies() const { return resume != std::numeric_limits<int32_t>::min(); }
};
// The head of a ray whose kept segments are segments[begin, end), with first_sample `before`.
Head head_of(const RayGeometry::Ray& ray, const std::vector<KeptSegment>& segments, uint32_t begin, uint32_t end, int32_t before,
             const BlockLattice& lattice) {
  Head head;
  if (before <= ray.first) return head;
  uint32_t at = begin;
  while (at < end && segments[at].start <= before) ++at;
  while (at-- > begin) {
    const KeptSegment& k = segments[at];
    if (k.start <= ray.first) break;  // nothing before it to skip
    if (!walk_resumes_at(ray, k.start, lattice)) continue;
    head.kept_end = at, head.resume = k.start, head.ordinal = k.ordinal;
    break;
  }
  return head;
}

// What a packet of four re-cast pixels (tile-local indices local[0..3]) needs to walk its
// segments: which blocks are dirty, the pixels' kept partials from the last frame, and where the
// new ones go (PacketMarcher::composite_segments): `out`, per lane, emptied here (the caller keeps
// them from packet to packet, so that no packet allocates).
template <class Packets>
struct PacketSegments {
  static constexpr uint32_t kLanes = Packets::kLanes;
  PacketSegments(const RayGeometry::Ray* const* packet_rays, const TileCache& old_cache, const uint32_t (&local)[kLanes],
                 const DirtyRegion& dirty_region, const BlockLattice& block_lattice, const Tail (&lane_tails)[kLanes],
                 const Head (&lane_heads)[kLanes], std::vector<KeptSegment> (&lane_out)[kLanes])
      : old(old_cache), dirty(dirty_region), lattice(block_lattice), rays(packet_rays), out(lane_out) {
    for (uint32_t l = 0; l < kLanes; ++l) {
      out[l].clear();
      old_at[l] = old.begin(local[l]);
      old_end[l] = old.end(local[l]);
      old_reached[l] = reached_segments(old.reached[local[l]]);
      tail[l] = lane_tails[l];
      head[l] = lane_heads[l];
      walking[l] = !head[l].applies();
    }
  }
  // Called for a lane's segments in order, each at the sample where the one before ended.
  // Returns the segment's ordinal too: a head's segments, and the resumed one, have their own.
  typename Packets::Segment begin(int l, int32_t n, uint32_t ordinal) {
    if (in_tail[l] || tail[l].applies(n, ordinal, old_reached[l])) return tail_segment(l, n, ordinal);
    if (!walking[l]) {
      if (n < head[l].resume) return head_segment(l, n);
      walking[l] = true;
      ordinal = head[l].ordinal;  // n is the resumed segment's first sample
      walk[l].start(*rays[l], n, lattice);
    } else if (ordinal == 0) {
      walk[l].start(*rays[l], n, lattice);
    }
    start[l] = n;
    const auto [block, end] = walk[l].next();
    while (old_at[l] < old_end[l] && old.segments[old_at[l]].ordinal < ordinal) ++old_at[l];
    if (ordinal >= old_reached[l] || dirty.segment_dirty(block, *rays[l], n, end - 1)) return {end, false, ordinal, {}};
    const bool found = old_at[l] < old_end[l] && old.segments[old_at[l]].ordinal == ordinal;
    return {end, true, ordinal, found ? old.segments[old_at[l]].partial : Partial{}};
  }
  void emit(int l, uint32_t ordinal, const Partial& part) { out[l].push_back({ordinal, start[l], part}); }
  void reached(int l, uint32_t segments, bool ended) {
    // A tail closed to its end reached every segment the last frame did.
    reached_count[l] = reached_value(in_tail[l] && ended ? old_reached[l] : segments, ended);
  }

  // The next kept segment of the tail: each but the last ends one sample on (a lane's segments
  // each hold a sample, so the tail's fit before the ray's end), the last at the ray's end.
  typename Packets::Segment tail_segment(int l, int32_t n, uint32_t ordinal) {
    in_tail[l] = true;
    while (old_at[l] < old_end[l] && old.segments[old_at[l]].ordinal < ordinal) ++old_at[l];
    if (old_at[l] == old_end[l]) return {rays[l]->last + 1, true, ordinal, {}};  // nothing left adds
    const KeptSegment& k = old.segments[old_at[l]++];
    start[l] = k.start;
    return {old_at[l] == old_end[l] ? rays[l]->last + 1 : n + 1, true, k.ordinal, k.partial};
  }
  // The next kept segment of the head, likewise: each but the last ends one sample on, the last
  // where the walk resumes. A head with none (the kept segments begin at the resumed one) is one
  // segment that adds nothing.
  typename Packets::Segment head_segment(int l, int32_t n) {
    if (old_at[l] == head[l].kept_end) return {head[l].resume, true, 0, {}};
    const KeptSegment& k = old.segments[old_at[l]++];
    start[l] = k.start;
    return {old_at[l] == head[l].kept_end ? head[l].resume : n + 1, true, k.ordinal, k.partial};
  }

  const TileCache& old;
  const DirtyRegion& dirty;
  const BlockLattice& lattice;
  const RayGeometry::Ray* const* rays;
  BlockWalk walk[kLanes];
  uint32_t old_at[kLanes], old_end[kLanes], old_reached[kLanes];
  Tail tail[kLanes];
  bool in_tail[kLanes] = {};
  Head head[kLanes];
  bool walking[kLanes] = {};  // past the head
  int32_t start[kLanes] = {};  // the first sample of the segment begun last
  std::vector<KeptSegment> (&out)[kLanes];
  uint32_t reached_count[kLanes] = {};
};

}  // namespace

v4d::Result<v4d::ImageRgbaF> RayCaster::render(const BrickFrame& frame, const RenderSettings& settings) {
  V4D_ASSIGN_OR_RETURN(const v4d::ImageRgbaF* image, render_kept(frame, settings));
  return *image;
}

v4d::Status RayCaster::render_into(const BrickFrame& frame, const RenderSettings& settings, v4d::ImageRgbaF& out) {
  V4D_ASSIGN_OR_RETURN(const v4d::ImageRgbaF* image, render_kept(frame, settings));
  out = *image;  // into out's memory where it is large enough
  return v4d::Status();
}

v4d::Result<const v4d::ImageRgbaF*> RayCaster::render_view(const BrickFrame& frame, const RenderSettings& settings,
                                                           v4d::ImageRgbaF& /*scratch*/) {
  return render_kept(frame, settings);
}

v4d::Result<const v4d::ImageRgbaF*> RayCaster::render_kept(const BrickFrame& frame, const RenderSettings& settings) {
  State& s = *state_;
  const std::optional<NextFrame> next = std::exchange(s.next, std::nullopt);
  const uint32_t edge = s.options.block_edge;
  if (edge < 8 || edge > 256 || edge % internal::kCellEdge != 0) {
    return Status(ErrorCode::kInvalidArgument, "raycast: the render-block edge must be a multiple of 8 in 8..256");
  }
  if (!frame.info || !frame.volume) return Status(ErrorCode::kInvalidArgument, "raycast: the frame has no volume");
  const v4d::Volume& volume = *frame.volume;
  V4D_RETURN_IF_ERROR(check_volume(volume, *frame.info));
  v4d::ThreadPool& pool = settings.pool ? *settings.pool : v4d::default_thread_pool();
  const v4d::Dims dims = volume.dims();
  const v4d::Dims blocks = {(dims.x + edge - 1) / edge, (dims.y + edge - 1) / edge, (dims.z + edge - 1) / edge};

  // `same_volume`: the kept min–max grid and gradients describe the previous frame, so this
  // frame's changes update them (they depend on the voxels and the affine, not on the view).
  // `same`: the settings are the same too, so the changes also say which blocks are dirty.
  const bool gradients = needs_gradients(settings);
  const VolumeShape shape = shape_of(frame);
  const bool same_volume = s.valid && !frame.all_changed && s.shape == shape;
  const bool same = same_volume && same_settings(s.settings, settings);
  s.valid = false;
  s.stats = RenderStats{};
  s.stats.blocks_total = blocks.voxel_count();
  V4D_ASSIGN_OR_RETURN(const auto to_world, gradient_to_world(settings, *frame.info));
  if (same_volume) {
    s.grid.update(volume, frame.changed, pool);
  } else {
    s.grid.build(volume, pool);
  }
  // Gradients are computed after prepare() has classified the cells, where this frame samples.
  if (gradients) {
    if (same_volume && s.gradients_valid) {
      V4D_RETURN_IF_ERROR(s.gradients.invalidate(volume, to_world, frame.changed, gradient_limit()));
    } else {
      V4D_RETURN_IF_ERROR(s.gradients.reset(volume, to_world, gradient_limit()));
    }
  }
  s.gradients_valid = gradients;

  V4D_ASSIGN_OR_RETURN(auto prepared, prepare(volume, *frame.info, settings, s.grid, gradients ? &s.gradients : nullptr,
                                               s.options.closed_form, &s.lookups));
  if (gradients) s.gradients.ensure(volume, prepared->cell_class, pool);
  prepared->ctx.wide_vectors = s.options.wide_vectors && internal::cpu_runs_avx2_kernel();
  const Prepared& p = *prepared;
  // Where this frame's samples can differ from the last one's: near its changed voxels, and in
  // the cells it takes, skips or composites in closed form otherwise (MIP skips cells by their
  // minimum and maximum: every cell whose minimum or maximum can have changed).
  DirtyRegion& dirty = s.dirty;
  if (same) {
    std::vector<uint8_t>& cells_changed = s.cells_changed;
    cells_changed.assign(p.cell_class.size(), 0);
    if (settings.mode == RenderMode::kMip) {
      for (const VoxelBox& box : frame.changed) internal::mark_dependent_cells(box, s.grid.cells(), cells_changed);
    } else if (s.kept_class.size() == cells_changed.size()) {
      for (size_t i = 0; i < cells_changed.size(); ++i) {
        cells_changed[i] = p.cell_class[i] != s.kept_class[i] || p.cell_value[i] != s.kept_value[i];
      }
    } else {
      std::fill(cells_changed.begin(), cells_changed.end(), 1);
    }
    dirty.build(frame.changed, cells_changed, dims, edge);
  } else {
    dirty.set_all(blocks.voxel_count());
  }
  s.kept_class = p.cell_class;
  s.kept_value = p.cell_value;
  s.stats.blocks_dirty = dirty.dirty_blocks();
  const Camera& camera = settings.camera;
  const uint32_t width = camera.width, height = camera.height;

  const size_t image_pixels = size_t{width} * height;
  // Measured against the pixels the volume covers, not the whole image.
  uint64_t volume_pixels = image_pixels;
  {
    const double lo[3] = {-0.5, -0.5, -0.5}, hi[3] = {dims.x - 0.5, dims.y - 0.5, dims.z - 0.5};
    if (const auto rect = footprint(p.geometry, lo, hi)) {
      volume_pixels = static_cast<uint64_t>(std::max<int64_t>(0, (*rect)[2] - (*rect)[0] + 1) * std::max<int64_t>(0, (*rect)[3] - (*rect)[1] + 1));
    }
  }
  // Differential rendering loses once most rays must be cast again (each walks its whole run
  // list): then march the rays whole, keep no partials, and start keeping them again once a frame
  // changes little. A frame rendered afresh keeps them, unless playback announced a next frame
  // that will not reuse them. The share is that of the pixels whose rays cross a block with a
  // region, not of those near a region: where noise changes every piece, the regions hug the
  // changed body and its pixels are fewer than the limit, yet every segment of theirs is sampled
  // again, which costs more than marching them whole (the default demo: 64 against 50 ms a step).
  const uint64_t pixel_limit = static_cast<uint64_t>(s.options.reuse_limit * double(volume_pixels));
  const auto block_pixels = [&](const DirtyRegion& region) {
    std::vector<uint8_t>& pixels = s.block_pixel;
    pixels.assign(image_pixels, 0);
    return region.mark_block_pixels(p.geometry, width, pixels, pixel_limit);
  };
  const bool coherent = !same || s.stats.blocks_dirty == 0 || block_pixels(dirty) <= pixel_limit;
  bool use_partials = s.options.partials && (coherent || !s.options.reuse);
  // A frame that renders afresh keeps partials only for the next one; when playback says that
  // frame will be cast again mostly or wholly anyway (expect_next), keeping them is lost work.
  if (use_partials && s.options.reuse && !(same && s.partials_valid) && next) {
    bool next_coherent = !next->all_changed && next->shape == shape;
    if (next_coherent) {
      // An estimate (the next frame's cells are not classified yet): near its changed voxels.
      DirtyRegion next_dirty;
      next_dirty.build(next->changed, {}, dims, edge);
      next_coherent = block_pixels(next_dirty) <= pixel_limit;
    }
    use_partials = next_coherent;
  }
  const bool incremental = use_partials && s.options.reuse && same && s.partials_valid;
  s.partials_valid = false;
  if (!use_partials) {
    if (s.image.width != width || s.image.height != height) s.image = v4d::ImageRgbaF(width, height);
    std::vector<MarchCounters> counters;
    march_whole_image(p, volume.type(), settings, s.options.packets, pool, s.image, counters);
    add_counters(s.stats, counters);
    s.stats.pixels_rendered = image_pixels;
    s.stats.whole_rays = s.options.partials;
    s.keep(settings, frame);
    return &s.image;
  }
  // The pixels cast again, and where their rays can meet a region. Marked only now: where noise
  // changes everything, a frame marches whole rays, and marking the outlines of its thousands of
  // regions cost the 32-step abdomen 4–5 ms a step.
  std::vector<uint8_t>& dirty_pixel = s.dirty_pixel;
  dirty_pixel.assign(image_pixels, incremental ? 0 : 1);
  if (incremental && s.stats.blocks_dirty > 0) {
    dirty.place_segments();
    // Set for the dirty pixels, the only ones they are read for.
    s.last_sample.resize(image_pixels);
    s.first_sample.resize(image_pixels);
    dirty.mark_pixels(p.geometry, width, dirty_pixel, &s.last_sample, &s.first_sample);
  }
  if (!incremental) {
    dirty.set_all(blocks.voxel_count());
    s.stats.blocks_dirty = blocks.voxel_count();
    // Every pixel is cast below: the image of another frame of this size is written over.
    if (s.image.width != width || s.image.height != height) s.image = v4d::ImageRgbaF(width, height);
    // Sized for the frames that reuse this one's partials, here: their fresh pages (8 bytes a
    // pixel) then fault in within this frame, not the next (4.7 ms at 512×512 on a VM).
    s.last_sample.resize(image_pixels);
    s.first_sample.resize(image_pixels);
    s.tiles.assign(tile_count(camera, kKeptTile), {});
    s.tile_rays.assign(s.tiles.size(), {});
  }
  std::vector<MarchCounters> counters(s.tiles.size());
  std::vector<uint64_t> rendered(s.tiles.size(), 0);
  const BlockLattice lattice{edge, blocks, {int32_t(dims.x) - 1, int32_t(dims.y) - 1, int32_t(dims.z) - 1}};
  const RenderMode mode = settings.mode;
  // Tails need the kept partials of a frame that composites (MIP keeps maxima, not partials).
  const bool tails = incremental && mode == RenderMode::kComposite;

  v4d::visit_voxel_type(volume.type(), [&](auto tag) {
    using T = decltype(tag);
    using Packets = internal::PacketMarcher<T>;
    constexpr uint32_t kLanes = Packets::kLanes;
    static_assert(kLanes == kPacketLanes);
    const Marcher<T> marcher(p.ctx);
    const Packets packet_marcher(marcher);
    const bool use_packets = s.options.packets && mode == RenderMode::kComposite && Packets::can_use(p.ctx);
    // A packet casts three or four pixels, the fourth lane's ray done from the start (it loads no
    // corners): the one-ray code costs 1.7 times a packet lane per sample, and with four pixels
    // in a row to a packet it took 5 % of a later 4D frame's samples at the ends of the rows of
    // pixels to cast (steps 20–31 of the vessels on one thread, packets of three too: 20.90 →
    // 20.45 ms; of two: 20.65).
    constexpr uint32_t kMinLanes = 3;
    for_each_tile(camera, kKeptTile, pool, [&](uint32_t x0, uint32_t y0, uint32_t x1, uint32_t y1, size_t t) {
      // Most tiles of a later 4D frame hold no pixel to cast: a row's marks are compared whole.
      bool any = false;
      for (uint32_t y = y0; y < y1 && !any; ++y) {
        const uint8_t* row = dirty_pixel.data() + size_t{y} * width;
        any = std::find(row + x0, row + x1, uint8_t{1}) != row + x1;
      }
      if (!any) return;
      TileCache& old = s.tiles[t];
      std::vector<RayGeometry::Ray>& tile_rays = s.tile_rays[t];
      if (incremental && tile_rays.empty()) {
        tile_rays.reserve(size_t{x1 - x0} * (y1 - y0));
        for (uint32_t y = y0; y < y1; ++y)
          for (uint32_t x = x0; x < x1; ++x) tile_rays.push_back(p.geometry.ray(x, y));
      }
      // The ray of the pixel at `at` (tile-local) in row y, column x: the tile's, or set up in
      // `spare` (a frame rendered afresh).
      const auto ray_at = [&](uint32_t x, uint32_t y, uint32_t at, RayGeometry::Ray& spare) -> const RayGeometry::Ray& {
        if (incremental) return tile_rays[at];
        return spare = p.geometry.ray(x, y);
      };
      std::unique_ptr<TileScratch> scratch = s.scratch.take();
      MarchCounters count;  // local: neighbouring tiles' counters share cache lines
      uint64_t cast = 0;
      const uint32_t pixels = (x1 - x0) * (y1 - y0);
      // A frame rendered afresh casts every pixel: the tile's lists are written anew, and until
      // then each pixel's is empty (no partials, no tail, no head).
      if (!incremental || old.first.size() != pixels) old.reset(pixels);
      // A pixel's tail (Tail), where this frame reuses and composites.
      const auto tail_of = [&](uint32_t px, uint32_t py, uint32_t at) {
        Tail tail;
        if (!tails || !(old.reached[at] & kRayEnded)) return tail;
        const int32_t last = s.last_sample[size_t{py} * width + px];
        tail.from = last == std::numeric_limits<int32_t>::max() ? last : last + 1;
        tail.ended = true;
        return tail;
      };
      // A pixel's head (Head), likewise.
      const auto head_of_pixel = [&](const RayGeometry::Ray& ray, uint32_t px, uint32_t py, uint32_t at) {
        if (!tails) return Head{};
        return head_of(ray, old.segments, old.begin(at), old.end(at), s.first_sample[size_t{py} * width + px], lattice);
      };
      std::vector<KeptSegment>(&lane_out)[kLanes] = scratch->lane_out;  // a packet's new segments, per lane
      std::vector<KeptSegment>& fresh = scratch->out;                    // a one-ray cast's
      // A pixel at (x, y), tile-local index `local`, cast alone.
      const auto cast_one = [&](uint32_t x, uint32_t y, uint32_t local) {
        ++cast;
        fresh.clear();
        RayGeometry::Ray spare;
        const RayGeometry::Ray& ray = ray_at(x, y, local, spare);
        Partial acc = internal::empty_partial(mode);
        uint32_t old_at = old.begin(local);
        const uint32_t old_end = old.end(local);
        const uint32_t old_reached = reached_segments(old.reached[local]);
        const Tail tail = tail_of(x, y, local);
        uint32_t ordinal = 0;
        bool ended = true;  // walked to the ray's end, not stopped by ERT
        // Composites a segment's partial over acc; whether the ray is now opaque (ERT).
        const auto over = [&](const Partial& part) {
          const float w = 1.0f - acc.a;
          acc.r += w * part.r, acc.g += w * part.g, acc.b += w * part.b, acc.a += w * part.a;
          return acc.a >= p.ert;
        };
        int32_t n = ray.first;
        bool opaque = false;
        if (const Head head = head_of_pixel(ray, x, y, local); head.applies()) {
          for (; old_at < head.kept_end && !opaque; ++old_at) {
            const KeptSegment k = old.segments[old_at];
            fresh.push_back(k);
            if (over(k.partial)) ordinal = k.ordinal + 1, ended = false, opaque = true;
          }
          if (!opaque) n = head.resume, ordinal = head.ordinal;
        }
        BlockWalk walk;
        if (!opaque && n <= ray.last) walk.start(ray, n, lattice);
        for (; !opaque && n <= ray.last; ++ordinal) {
          if (tail.applies(n, ordinal, old_reached)) {
            // The kept segments left in the list, as PacketSegments closes a tail.
            while (old_at < old_end && old.segments[old_at].ordinal < ordinal) ++old_at;
            ordinal = old_reached;
            for (; old_at < old_end; ++old_at) {
              const KeptSegment k = old.segments[old_at];
              fresh.push_back(k);
              if (over(k.partial)) {
                ordinal = k.ordinal + 1, ended = false;
                break;
              }
            }
            break;
          }
          const auto [block, end] = walk.next();
          while (old_at < old_end && old.segments[old_at].ordinal < ordinal) ++old_at;
          Partial part = internal::empty_partial(mode);
          if (ordinal < old_reached && !dirty.segment_dirty(block, ray, n, end - 1)) {
            if (old_at < old_end && old.segments[old_at].ordinal == ordinal) part = old.segments[old_at].partial;
          } else if (mode == RenderMode::kMip) {
            marcher.maximum(ray, n, end - 1, part, count);
          } else {
            marcher.composite(ray, n, end - 1, part, p.ert, count);
          }
          const bool adds = mode == RenderMode::kMip ? part.r > -std::numeric_limits<float>::infinity() : part.a > 0;
          if (adds) fresh.push_back({ordinal, n, part});
          n = end;
          if (mode == RenderMode::kMip) {
            acc.r = std::max(acc.r, part.r);
          } else if (over(part)) {
            ++ordinal, ended = false;
            break;
          }
        }
        old.store(local, fresh.data(), static_cast<uint32_t>(fresh.size()), reached_value(ordinal, ended));
        finish_pixel(p, mode, acc, ray.first <= ray.last, s.image.at(x, y));
      };
      // Pixels (px[l], py[l]), tile-local index at[l], l < used, cast as one packet (the lanes
      // past them idle). Its lanes walk their segments exactly as cast_one does one ray's.
      const auto cast_packet = [&](const uint32_t (&px)[kLanes], const uint32_t (&py)[kLanes], const uint32_t (&at)[kLanes], uint32_t used) {
        RayGeometry::Ray spare[kLanes];
        const RayGeometry::Ray* lanes[kLanes];
        uint32_t lane_local[kLanes];
        Tail lane_tails[kLanes];
        Head lane_heads[kLanes];
        for (uint32_t l = 0; l < kLanes; ++l) {
          lane_local[l] = at[l < used ? l : 0];
          if (l < used) {
            lanes[l] = &ray_at(px[l], py[l], at[l], spare[l]);
            lane_tails[l] = tail_of(px[l], py[l], at[l]);
            lane_heads[l] = head_of_pixel(*lanes[l], px[l], py[l], at[l]);
          } else {
            spare[l] = *lanes[0];
            spare[l].first = 1, spare[l].last = 0;
            lanes[l] = &spare[l];
          }
        }
        PacketSegments<Packets> segments(lanes, old, lane_local, dirty, lattice, lane_tails, lane_heads, lane_out);
        Partial acc[kLanes];
        packet_marcher.composite_segments(lanes, p.ert, segments, acc, count);
        for (uint32_t l = 0; l < used; ++l) {
          old.store(at[l], segments.out[l].data(), static_cast<uint32_t>(segments.out[l].size()), segments.reached_count[l]);
          finish_pixel(p, mode, acc[l], lanes[l]->first <= lanes[l]->last, s.image.at(px[l], py[l]));
          ++cast;
        }
      };
      // Pixels to cast again go as packets of the 2×2 quads that hold three or four of them:
      // neighbours in both directions cross the same blocks and regions more alike than four in
      // a row, so that fewer lanes idle while the others sample (85 → 88 % of a later vessels
      // step's lane steps sample). The pixels of the other quads of two rows gather into packets
      // of their own while they lie within kGather columns of the first; the rest go alone.
      // Steps 16–31 of the vessels on one thread: 17.45 → 17.05 ms (quads alone: 17.20).
      constexpr uint32_t kGather = 4;
      const uint32_t tile_width = x1 - x0;
      // Calls visit(x, y, tile-local index) for the pixels to cast of the quad at (qx, qy).
      const auto for_quad_pixels = [&](uint32_t qx, uint32_t qy, auto&& visit) {
        for (uint32_t y = qy; y < std::min(qy + 2, y1); ++y)
          for (uint32_t x = qx; x < std::min(qx + 2, x1); ++x) {
            if (dirty_pixel[size_t{y} * width + x]) visit(x, y, (y - y0) * tile_width + (x - x0));  // the others keep their lists
          }
      };
      for (uint32_t y = y0; y < y1; y += 2) {
        uint32_t gx[kLanes], gy[kLanes], gat[kLanes], gathered = 0;
        const auto flush = [&] {
          if (use_packets && gathered >= kMinLanes) {
            cast_packet(gx, gy, gat, gathered);
          } else {
            for (uint32_t l = 0; l < gathered; ++l) cast_one(gx[l], gy[l], gat[l]);
          }
          gathered = 0;
        };
        for (uint32_t x = x0; x < x1; x += 2) {
          // The next quad's kept lists and rays are fetched while this one's packet runs: a
          // pixel's list (some 15 segments, 6 cache lines) was last touched a frame ago, and its
          // first reads (head_of) waited for memory. Two threads, later vessels MVD cycles,
          // medians of 8: 6.55 → 6.30 ms. Fetched at the tile's start instead, they came too
          // early to help.
          if (incremental && x + 2 < x1) {
            for_quad_pixels(x + 2, y, [&](uint32_t, uint32_t, uint32_t a) {
              const auto* from = reinterpret_cast<const char*>(old.segments.data() + old.begin(a));
              const auto* to = reinterpret_cast<const char*>(old.segments.data() + old.end(a));
              for (; from < to; from += 64) _mm_prefetch(from, _MM_HINT_T0);
              _mm_prefetch(reinterpret_cast<const char*>(&tile_rays[a]), _MM_HINT_T0);
            });
          }
          uint32_t px[kLanes], py[kLanes], at[kLanes], marked = 0;
          for_quad_pixels(x, y, [&](uint32_t qx, uint32_t qy, uint32_t a) { px[marked] = qx, py[marked] = qy, at[marked++] = a; });
          if (use_packets && marked >= kMinLanes) {
            cast_packet(px, py, at, marked);
            continue;
          }
          for (uint32_t l = 0; l < marked; ++l) {
            if (gathered > 0 && px[l] >= gx[0] + kGather) flush();
            gx[gathered] = px[l], gy[gathered] = py[l], gat[gathered] = at[l];
            if (++gathered == kLanes) flush();
          }
        }
        flush();
      }
      old.compact(fresh);
      s.scratch.give(std::move(scratch));
      counters[t] = count;
      rendered[t] = cast;
    });
  });
  add_counters(s.stats, counters);
  for (uint64_t r : rendered) s.stats.pixels_rendered += r;
  s.stats.reused = incremental;
  s.keep(settings, frame);
  s.partials_valid = true;
  return &s.image;
}

// ---------------------------------------------------------------------------------------------
// The regular baseline.

v4d::Result<v4d::ImageRgbaF> render_regular(const v4d::Volume& volume, const v4d::VolumeInfo& info,
                                            const RenderSettings& settings, RenderStats* stats) {
  return RegularRayCaster().render(volume, info, settings, stats);
}

RegularRayCaster::RegularRayCaster() : caster_(regular_ray_caster_options()) {}

v4d::Result<v4d::ImageRgbaF> RegularRayCaster::render(const v4d::Volume& volume, const v4d::VolumeInfo& info,
                                                      const RenderSettings& settings, RenderStats* stats) {
  // A dense frame has all_changed set: the grid and gradients are computed afresh, into the
  // memory of the last step's.
  auto image = caster_.render(dense_frame(volume, info), settings);
  if (stats) *stats = caster_.last_stats();
  return image;
}

v4d::Status RegularRayCaster::render_into(const v4d::Volume& volume, const v4d::VolumeInfo& info, const RenderSettings& settings,
                                          v4d::ImageRgbaF& out, RenderStats* stats) {
  V4D_RETURN_IF_ERROR(caster_.render_into(dense_frame(volume, info), settings, out));
  if (stats) *stats = caster_.last_stats();
  return v4d::Status();
}

v4d::Result<v4d::ImageRgbaF> RegularRayCaster::render(const BrickFrame& frame, const RenderSettings& settings) {
  if (!frame.volume || !frame.info) return Status(ErrorCode::kInvalidArgument, "regular: the frame has no volume");
  return render(*frame.volume, *frame.info, settings);
}

v4d::Status RegularRayCaster::render_into(const BrickFrame& frame, const RenderSettings& settings, v4d::ImageRgbaF& out) {
  if (!frame.volume || !frame.info) return Status(ErrorCode::kInvalidArgument, "regular: the frame has no volume");
  return render_into(*frame.volume, *frame.info, settings, out);
}

v4d::Result<v4d::ImageRgbaF> render_fused(const v4d::Volume& first, const v4d::Volume& second, const v4d::VolumeInfo& info,
                                          const RenderSettings& settings, const Fusion& fusion, RenderStats* stats) {
  V4D_RETURN_IF_ERROR(check_volume(first, info));
  if (second.dims() != first.dims()) {
    return Status(ErrorCode::kInvalidArgument, "fusion: the volumes differ in size (" + v4d::to_string(first.dims()) + " vs " +
                                                   v4d::to_string(second.dims()) + "): they must be registered on one grid");
  }
  if (settings.mode != RenderMode::kComposite) return Status(ErrorCode::kInvalidArgument, "fusion: composite mode only");
  TransferFunction weight_tf[2];
  for (int i = 0; i < 2; ++i) {
    const auto& w = i == 0 ? fusion.first_weight : fusion.second_weight;
    weight_tf[i].opacity = w.empty() ? std::vector<std::array<double, 2>>{{0, 0.5}} : w;
    weight_tf[i].colour = {{weight_tf[i].opacity.front()[0], 0, 0, 0}};
    auto valid = weight_tf[i].validate();
    if (!valid.ok()) return Status(ErrorCode::kInvalidArgument, "fusion: integration factors: " + valid.message());
  }
  v4d::ThreadPool& pool = settings.pool ? *settings.pool : v4d::default_thread_pool();
  V4D_ASSIGN_OR_RETURN(const auto to_world, gradient_to_world(settings, info));
  CellGrid grids[2];
  internal::GradientVolume gradients[2];
  const v4d::Volume* volumes[2] = {&first, &second};
  std::unique_ptr<Prepared> prepared[2];
  RenderSettings each = settings;
  for (int i = 0; i < 2; ++i) {
    v4d::VolumeInfo one = info;
    one.type = volumes[i]->type();
    grids[i].build(*volumes[i], pool);
    V4D_RETURN_IF_ERROR(gradients[i].build(*volumes[i], to_world, pool, gradient_limit()));
    if (i == 1) each.tf = fusion.second_tf;
    V4D_ASSIGN_OR_RETURN(prepared[i], prepare(*volumes[i], one, each, grids[i], &gradients[i], /*closed_form=*/false, nullptr));
  }
  const internal::TfTable weight_first(weight_tf[0], 1.0), weight_second(weight_tf[1], 1.0);
  const internal::FusedMarcher marcher(prepared[0]->ctx, prepared[1]->ctx, weight_first, weight_second);
  const Prepared& p = *prepared[0];
  const Camera& camera = settings.camera;
  v4d::ImageRgbaF image(camera.width, camera.height);
  std::vector<MarchCounters> counters(tile_count(camera, kTile));
  for_each_tile(camera, kTile, pool, [&](uint32_t x0, uint32_t y0, uint32_t x1, uint32_t y1, size_t t) {
    MarchCounters count;  // local: neighbouring tiles' counters share cache lines
    for (uint32_t y = y0; y < y1; ++y) {
      for (uint32_t x = x0; x < x1; ++x) {
        const RayGeometry::Ray ray = p.geometry.ray(x, y);
        Partial acc;
        if (ray.first <= ray.last) marcher.composite(ray, ray.first, ray.last, acc, p.ert, count);
        finish_pixel(p, RenderMode::kComposite, acc, ray.first <= ray.last, image.at(x, y));
      }
    }
    counters[t] = count;
  });
  if (stats) {
    *stats = RenderStats{};
    add_counters(*stats, counters);
    stats->pixels_rendered = uint64_t{camera.width} * camera.height;
  }
  return image;
}

RayCasterOptions regular_ray_caster_options() {
  RayCasterOptions o;
  o.partials = false;
  o.reuse = false;
  o.closed_form = false;
  return o;
}

}  // namespace render
