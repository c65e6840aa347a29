// Four rays of neighbouring pixels composited in lock-step, sample index by sample index, with
// the per-sample arithmetic in SSE lanes: the ray-caster's kernel for rays marched whole
// (composite()) and for the block-wise renderer's rays cut into render-block segments
// (composite_segments()). Each lane takes exactly the samples its ray takes alone — the same
// segments and min–max cell runs, cut at the same points, the same closed-form runs and kept
// partials — and evaluates them with the same IEEE operations in the same order, so every pixel
// is bit-identical to marching its ray alone (tests hold both uses to that). What changes is the
// cost: one ray's chain of dependent operations per sample is long, and four rays, pipelined
// over three samples (interpolate n + 2, classify and shade n + 1, composite n), keep the core
// busy while it runs. The kernel has a baseline (SSE2) and an AVX2 build (see march()).
//
// Lanes that are between their runs, before their next segment to sample or terminated are
// masked off; their corners are still loaded (every clamped sample point has a valid cell), so
// that their arithmetic does not branch. Lanes whose ray is done (past its end or its last
// segment) load none. Limits, checked by can_use(): composite mode (the callers' check) and no
// gradient-dependent opacity; anything else marches ray by ray.
#ifndef RENDER_SRC_PACKET_MARCH_H_
#define RENDER_SRC_PACKET_MARCH_H_

#include <xmmintrin.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "float4.h"
#include "ray_march.h"

// Whether the kernel also has an AVX2 build to dispatch to (x86-64 with GCC or Clang, when the
// whole build does not already target AVX2).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__AVX2__)
#define V4D_RENDER_AVX2 1
#else
#define V4D_RENDER_AVX2 0
#endif

namespace render::internal {

// Whether this CPU (and OS) runs the kernel's AVX2 build.
inline bool cpu_runs_avx2_kernel() {
#if V4D_RENDER_AVX2
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

template <class T>
class PacketMarcher {
 public:
  static constexpr int kLanes = 4;

  explicit PacketMarcher(const Marcher<T>& marcher) : m_(marcher), c_(marcher.context()) {}

  // Whether these settings are within the packet kernel's limits.
  static bool can_use(const MarchContext& c) { return !c.gradient_opacity; }

  // Composites samples first..last of each of the four rays into acc[lane] (from empty).
  void composite(const RayGeometry::Ray* const rays[kLanes], float ert, Partial acc[kLanes], MarchCounters& count) const {
    march<WholeRays>(rays, ert, nullptr, acc, count);
  }

  // Block-wise, as the block-wise renderer walks a ray: the ray is cut into segments where it
  // crosses render-block faces; each segment composites from empty into its partial (stopping
  // once the partial reaches ert), which `blocks` keeps, and the partials composite with the over
  // operator into acc[lane] (stopping once that reaches ert). `blocks` says for each segment where
  // it ends, whether a kept partial stands for it, and its ordinal (the one asked for, or a
  // later one, when those between add nothing):
  //   Segment begin(int lane, int32_t n, uint32_t ordinal);  // {end, kept, ordinal, partial}
  //   void emit(int lane, uint32_t ordinal, const Partial&);  // a segment that adds something
  //   void reached(int lane, uint32_t segments, bool ended);  // the ray is done: at its end, or ERT
  template <class Blocks>
  void composite_segments(const RayGeometry::Ray* const rays[kLanes], float ert, Blocks& blocks, Partial acc[kLanes],
                          MarchCounters& count) const {
    march<Blocks>(rays, ert, &blocks, acc, count);
  }
  struct Segment {
    int32_t end;       // the first sample past the segment
    bool kept;         // `partial` stands for the segment: nothing to sample
    uint32_t ordinal;  // the segment's position along the ray
    Partial partial;
  };

 private:
  struct WholeRays {};

  // The kernel is compiled twice: for the baseline ISA (SSE2), and for AVX2, which the context
  // picks where the CPU has it (wide_vectors). Both evaluate the same IEEE operations in the same
  // order and give bit-identical pixels. The AVX2 target leaves FMA out on purpose: with it, a
  // compiler may fuse a + w·(b − a) into one rounding (Clang does so by default), and the two
  // builds would differ. AVX2 just encodes the same operations better.
  template <class Blocks>
  void march(const RayGeometry::Ray* const rays[kLanes], float ert, Blocks* blocks, Partial acc[kLanes], MarchCounters& count) const {
#if V4D_RENDER_AVX2
    if (c_.wide_vectors) return march_avx2<Blocks>(rays, ert, blocks, acc, count);
#endif
    march_body<Blocks>(rays, ert, blocks, acc, count);
  }
#if V4D_RENDER_AVX2
  template <class Blocks>
  [[gnu::target("avx2"), gnu::noinline]] void march_avx2(const RayGeometry::Ray* const rays[kLanes], float ert, Blocks* blocks,
                                                          Partial acc[kLanes], MarchCounters& count) const {
    march_body<Blocks>(rays, ert, blocks, acc, count);
  }
#endif

  template <class Blocks>
  [[gnu::always_inline]] void march_body(const RayGeometry::Ray* const rays[kLanes], float ert, Blocks* blocks, Partial acc[kLanes],
                                         MarchCounters& count) const {
    constexpr bool kSegments = !std::is_same_v<Blocks, WholeRays>;
    int32_t first[kLanes], last[kLanes], run_end[kLanes], segment_end[kLanes];
    uint32_t ordinal[kLanes];
    bool live[kLanes], sampling[kLanes], in_segment[kLanes];
    int32_t n = std::numeric_limits<int32_t>::max();
    Float4 ox, oy, oz, sx, sy, sz, lx, ly, lz;
    for (int l = 0; l < kLanes; ++l) {
      const RayGeometry::Ray& r = *rays[l];
      first[l] = r.first, last[l] = r.last;
      live[l] = r.first <= r.last;
      sampling[l] = false;
      in_segment[l] = false;
      ordinal[l] = 0;
      run_end[l] = r.first;  // the lane looks up its first cell when n reaches its first sample
      segment_end[l] = kSegments ? r.first : std::numeric_limits<int32_t>::max();
      if (live[l]) n = std::min(n, r.first);
      if constexpr (kSegments) {
        if (!live[l]) blocks->reached(l, 0, true);
      }
      ox[l] = r.origin[0], oy[l] = r.origin[1], oz[l] = r.origin[2];
      sx[l] = r.step[0], sy[l] = r.step[1], sz[l] = r.step[2];
      lx[l] = r.light[0], ly[l] = r.light[1], lz[l] = r.light[2];
    }
    // Samples composite into the partial (pr, pg, pb, pa): a segment's, or the whole ray's.
    Float4 pr{}, pg{}, pb{}, pa{};
    Partial total[kLanes];  // segments: what the closed segments composite to
    // The block-wise renderer's step past a segment: keep its partial if it adds, then over.
    // Returns whether the ray is now opaque (ERT). (`kept` is `blocks`, typed only where there
    // are segments.)
    const auto close_segment = [&](auto* kept, int l, const Partial& part) {
      if (part.a > 0) kept->emit(l, ordinal[l], part);
      Partial& t = total[l];
      const float w = 1.0f - t.a;
      t.r += w * part.r, t.g += w * part.g, t.b += w * part.b, t.a += w * part.a;
      ++ordinal[l];
      return t.a >= ert;
    };
    // Per lane, counted by subtracting the lane masks (−1 where set); a ray has at most 2·10⁶
    // samples (RayGeometry::make), so int32 lanes hold them.
    Int4 samples{}, shaded{};
    uint64_t closed_form_runs = 0;
    const Lanes3 rays_at{ox, oy, oz, sx, sy, sz}, light{lx, ly, lz, {}, {}, {}};
    Classified current;  // sample `ready`, classified
    Interpolated ahead;  // sample ready + 1, interpolated
    int32_t ready = std::numeric_limits<int32_t>::min();
    while (true) {
      // Lanes at the end of a segment or run go on to the next; then all lanes go on together
      // until the first of them reaches the end of its run.
      bool any_live = false, any_sampling = false;
      int32_t next = std::numeric_limits<int32_t>::max();
      Int4 mask{};
      for (int l = 0; l < kLanes; ++l) {
        if (!live[l]) continue;
        if constexpr (kSegments) {
          if (n == segment_end[l]) {
            // Kept segments take no samples: each is closed as soon as the one before it, one
            // after another up to the next segment to sample, rather than the lane waiting for
            // the packet to reach each one's end.
            bool opaque = in_segment[l] && close_segment(blocks, l, Partial{pr[l], pg[l], pb[l], pa[l]});
            int32_t at = n;
            while (!opaque && at <= last[l]) {
              const Segment segment = blocks->begin(l, at, ordinal[l]);
              ordinal[l] = segment.ordinal;
              if (!segment.kept) {
                segment_end[l] = segment.end;
                break;
              }
              opaque = close_segment(blocks, l, segment.partial);
              at = segment.end;
            }
            if (opaque || at > last[l]) {
              live[l] = false;
              blocks->reached(l, ordinal[l], !opaque);
              continue;
            }
            in_segment[l] = true;
            pr[l] = pg[l] = pb[l] = pa[l] = 0.0f;
            sampling[l] = false;
            run_end[l] = at;  // the segment to sample begins at `at`: its first run is looked up there
          }
        } else if (n > last[l]) {
          live[l] = false;
          continue;
        }
        if (n == run_end[l]) {
          const auto run = m_.run_at(*rays[l], n, (kSegments ? segment_end[l] : last[l] + 1) - 1);
          run_end[l] = run.end;
          sampling[l] = run.kind == kSampleCell;
          if (run.kind == kConstantCell) {
            // Marcher::composite's closed form, on this lane's partial.
            Partial part{pr[l], pg[l], pb[l], pa[l]};
            m_.closed_form(*rays[l], (*c_.cell_value)[run.cell], run_end[l] - n, part);
            ++closed_form_runs;
            pr[l] = part.r, pg[l] = part.g, pb[l] = part.b, pa[l] = part.a;
            if (part.a >= ert) stop_lane<kSegments>(l, live, sampling, run_end, segment_end);
            if (!live[l]) continue;
          }
        }
        any_live = true;
        next = std::min(next, std::min(run_end[l], segment_end[l]));
        if (sampling[l] && n >= first[l]) {
          any_sampling = true;
          mask[l] = -1;
        }
      }
      if (!any_live) break;
      // Lanes past their ray (or, with segments, past its last segment) take no more samples:
      // their corners are not loaded. 9 % of a later 4D frame's lane steps.
      unsigned dead = 0;
      for (int l = 0; l < kLanes; ++l) dead |= live[l] ? 0u : 1u << l;
      if (!any_sampling) {
        n = next;
        continue;
      }
      // Software-pipelined in three stages: while sample n is composited, sample n + 1 is
      // classified and shaded and the corners of sample n + 2 are loaded and interpolated, so
      // that the next samples' loads and long chains of dependent operations (lookup, square
      // root, division, lookup) overlap this one's instead of waiting for it.
      if (ready != n) {
        Interpolated now;
        interpolate(n, rays_at, dead, now);
        classify(now, light, current);
        interpolate(n + 1, rays_at, dead, ahead);
      }
      for (; n < next; ++n) {
        Interpolated after;
        interpolate(n + 2, rays_at, dead, after);
        Classified following;
        classify(ahead, light, following);
        const Classified now = current;
        current = following;
        ahead = after;
        ready = n + 1;
        // Marcher::sample on the lanes that take sample n and see something: w = (1 − a)·α,
        // then each channel, in the same order.
        samples -= mask;
        const Int4 added = mask & now.visible;
        const unsigned added_bits = movemask(added);
        if (!added_bits) continue;
        if (c_.shade) shaded -= added;
        const Float4 w = (1.0f - pa) * now.alpha;
        pr = select4(added, pr + w * now.r, pr);
        pg = select4(added, pg + w * now.g, pg);
        pb = select4(added, pb + w * now.b, pb);
        pa = select4(added, pa + w, pa);
        const Int4 stops = added & (pa >= Float4{} + ert);
        if (movemask(stops)) {
          for (int l = 0; l < kLanes; ++l) {
            if (stops[l]) stop_lane<kSegments>(l, live, sampling, run_end, segment_end), mask[l] = 0;
          }
          if (!movemask(mask)) {
            ++n;
            break;
          }
        }
      }
    }
    for (int l = 0; l < kLanes; ++l) acc[l] = kSegments ? total[l] : Partial{pr[l], pg[l], pb[l], pa[l]};
    for (int l = 0; l < kLanes; ++l) count.samples += uint32_t(samples[l]), count.shaded += uint32_t(shaded[l]);
    count.closed_form_runs += closed_form_runs;
  }

  // The lane's partial reached ert: a whole ray stops; a segment takes no more samples and waits
  // for its end.
  template <bool kSegments>
  static void stop_lane(int l, bool live[], bool sampling[], int32_t run_end[], const int32_t segment_end[]) {
    if (kSegments) {
      sampling[l] = false;
      run_end[l] = segment_end[l];
    } else {
      live[l] = false;
    }
  }

  struct Lanes3 {
    Float4 x, y, z, sx, sy, sz;  // per lane: a ray's origin and step, or the light vector
  };
  struct Interpolated {
    Float4 value{}, gx{}, gy{}, gz{};
  };
  struct Classified {
    Float4 r{}, g{}, b{}, alpha{};
    Int4 visible{};  // raw opacity > 0
  };
  static unsigned movemask(Int4 mask) { return static_cast<unsigned>(_mm_movemask_ps(reinterpret_cast<Float4>(mask))); }

  // Sample n of the four rays (RayGeometry::sample_point per lane): value and gradient.
  // Lanes set in `dead` come out as zeros.
  [[gnu::always_inline]] void interpolate(int32_t n, const Lanes3& rays, unsigned dead, Interpolated& out) const {
    const Float4 t = Float4{} + static_cast<float>(n);
    corners_and_value(rays.x + t * rays.sx, rays.y + t * rays.sy, rays.z + t * rays.sz, dead, out.value, out.gx, out.gy, out.gz);
  }

  // Marcher::evaluate after the interpolation: the TF lookup, then shading where any lane
  // sees something.
  [[gnu::always_inline]] void classify(const Interpolated& in, const Lanes3& light, Classified& out) const {
    Float4 rgba[kLanes], raw;
    c_.table->at4(in.value, rgba, raw);
    out.visible = raw > Float4{};
    if (!movemask(out.visible)) return;
    Float4 r = rgba[0], g = rgba[1], b = rgba[2], alpha = rgba[3];
    _MM_TRANSPOSE4_PS(r, g, b, alpha);
    if (c_.shade) shade(in.gx, in.gy, in.gz, light.x, light.y, light.z, r, g, b);
    out.r = r, out.g = g, out.b = b, out.alpha = alpha;
  }

  // Marcher::corner_of and Marcher::evaluate's interpolation, per lane.
  [[gnu::always_inline]] void corners_and_value(Float4 px, Float4 py, Float4 pz, unsigned dead, Float4& value, Float4& gx, Float4& gy,
                                                Float4& gz) const {
    // std::min(std::max(p, 0), top) and std::min(int(q), last_cell), as the scalar code has them.
    const Float4 qx = clamp_to(px, m_.top_[0]), qy = clamp_to(py, m_.top_[1]), qz = clamp_to(pz, m_.top_[2]);
    const Int4 ix = min_int(__builtin_convertvector(qx, Int4), m_.last_cell_[0]);
    const Int4 iy = min_int(__builtin_convertvector(qy, Int4), m_.last_cell_[1]);
    const Int4 iz = min_int(__builtin_convertvector(qz, Int4), m_.last_cell_[2]);
    const Float4 fx = qx - __builtin_convertvector(ix, Float4);
    const Float4 fy = qy - __builtin_convertvector(iy, Float4);
    const Float4 fz = qz - __builtin_convertvector(iz, Float4);
    int64_t at[kLanes];
    for (int l = 0; l < kLanes; ++l) at[l] = ix[l] + int64_t{iy[l]} * m_.stride_[1] + int64_t{iz[l]} * m_.stride_[2];
    if (c_.gradients) {
      const Float4* grad = c_.gradients;
      const int64_t sx = m_.sx_, sy = m_.sy_, sz = m_.sz_;
      Float4 r[kLanes];
      for (int l = 0; l < kLanes; ++l) {
        if (dead >> l & 1) {
          r[l] = Float4{};
          continue;
        }
        const int64_t o = at[l];
        const Float4 c00 = lerp4(grad[o], grad[o + sx], fx[l]);
        const Float4 c10 = lerp4(grad[o + sy], grad[o + sy + sx], fx[l]);
        const Float4 c01 = lerp4(grad[o + sz], grad[o + sz + sx], fx[l]);
        const Float4 c11 = lerp4(grad[o + sz + sy], grad[o + sz + sy + sx], fx[l]);
        r[l] = lerp4(lerp4(c00, c10, fy[l]), lerp4(c01, c11, fy[l]), fz[l]);
      }
      _MM_TRANSPOSE4_PS(r[0], r[1], r[2], r[3]);
      value = r[0], gx = r[1], gy = r[2], gz = r[3];
    } else {
      for (int l = 0; l < kLanes; ++l) {
        const float f[3] = {fx[l], fy[l], fz[l]};
        value[l] = dead >> l & 1 ? 0.0f : m_.trilinear(at[l], f);
      }
    }
  }

  // std::min(std::max(p, 0.0f), top): max(p, 0) is (p < 0 ? 0 : p), min(q, top) is (top < q ? top : q).
  [[gnu::always_inline]] static Float4 clamp_to(Float4 p, float top) {
    const Float4 zero{}, t = Float4{} + top;
    const Float4 q = select4(p < zero, zero, p);
    return select4(t < q, t, q);
  }
  [[gnu::always_inline]] static Int4 min_int(Int4 a, int32_t b) {
    const Int4 bb = Int4{} + b;
    return select4(bb < a, bb, a);
  }

  // Marcher::shade, per lane.
  [[gnu::always_inline]] void shade(Float4 wx, Float4 wy, Float4 wz, Float4 lx, Float4 ly, Float4 lz, Float4& r, Float4& g,
                                    Float4& b) const {
    const Float4 magnitude = _mm_sqrt_ps(wx * wx + wy * wy + wz * wz);
    const Int4 lit = magnitude > Float4{} + c_.flat_epsilon;
    const Float4 dot = wx * lx + wy * ly + wz * lz;
    const Float4 abs_dot = reinterpret_cast<Float4>(reinterpret_cast<Int4>(dot) & 0x7fffffff);
    const Float4 ratio = abs_dot / magnitude;
    const Float4 one = Float4{} + 1.0f;
    const Float4 ndl = select4(ratio < one, ratio, one);  // std::min(1.0f, ratio)
    const Float4 k_flat = Float4{} + (c_.ambient + c_.diffuse);
    const Float4 k_lit = c_.ambient + c_.diffuse * ndl;
    const Float4 u = ndl * static_cast<float>(MarchContext::kSpecularIntervals);
    // Lanes that are not lit may hold NaN in u: they look up entry 0, and their result is
    // dropped. Lit lanes hold u in [0, kSpecularIntervals] (ndl is in [0, 1]), where the conversion
    // truncates as the scalar code's does.
    const Float4 zero{};
    const Float4 ul = select4(lit, u, zero);
    const Int4 i = min_int(__builtin_convertvector(ul, Int4), MarchContext::kSpecularIntervals - 1);
    const Float4 fraction = ul - __builtin_convertvector(i, Float4);
    Float4 s0, s1;
    load_pairs(c_.specular_pairs, i, s0, s1);
    const Float4 k = select4(lit, k_lit, k_flat);
    const Float4 s = select4(lit, c_.specular * (s0 + fraction * (s1 - s0)), zero);
    r = r * k + s;
    g = g * k + s;
    b = b * k + s;
  }

  const Marcher<T>& m_;
  const MarchContext& c_;
};

}  // namespace render::internal

#endif  // RENDER_SRC_PACKET_MARCH_H_
