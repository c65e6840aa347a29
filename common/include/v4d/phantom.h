// Built-in dynamic phantoms: deterministic 4D test data at any size, for tests, demo and
// benchmarks. Each yields its steps one at a time (nothing 4D is held in memory), and the same
// options give the same voxels on every machine and for every thread count.
//
//   vessels  A contrast bolus flowing through a branching vessel tree inside a head-like phantom;
//            the background is exactly 0 (empty) and only the vessels change: high temporal
//            coherence, like the thesis's HAND series.
//   heart    A beating heart in a torso, periodic (period_steps): cardiac states recur, which is
//            where clustering across time pays. Empty outside the body.
//   abdomen  Low coherence, like the thesis's ABDOMEN series: breathing motion with a
//            non-integer period, texture that changes everywhere, Rician noise in the background.
//
// Noise is scanner-like: Gaussian inside the body (vessels, heart), Rician everywhere (abdomen).
#ifndef V4D_PHANTOM_H_
#define V4D_PHANTOM_H_

#include <cstdint>
#include <memory>
#include <string_view>

#include "v4d/status.h"
#include "v4d/thread_pool.h"
#include "v4d/volume_sequence.h"

namespace v4d {

enum class PhantomKind : uint8_t { kVessels, kHeart, kAbdomen };

const char* phantom_kind_name(PhantomKind kind);  // "vessels", "heart", "abdomen"
Result<PhantomKind> parse_phantom_kind(std::string_view name);

struct PhantomOptions {
  PhantomKind kind = PhantomKind::kVessels;
  Dims dims{128, 128, 64};
  uint32_t steps = 10;
  VoxelType type = VoxelType::kU16;
  uint64_t seed = 1;
  // Noise standard deviation as a fraction of full scale (u8: 255, u16/i16: 4095 as 12-bit
  // scanners store, f32: 1.0); < 0 = the kind's default (vessels 0.006, heart 0.01, abdomen 0.03).
  double noise = -1.0;
  uint32_t period_steps = 8;  // heart: steps per cardiac cycle (≥ 1)
  // Pool that renders the slices (nullptr = default_thread_pool()). Not owned; must outlive the
  // sequence. The voxels do not depend on its size.
  ThreadPool* pool = nullptr;
};

// Intensity of full scale for a voxel type (see PhantomOptions::noise).
double phantom_full_scale(VoxelType type);

Result<std::unique_ptr<VolumeSequence>> make_phantom(const PhantomOptions& options);

}  // namespace v4d

#endif  // V4D_PHANTOM_H_
