#include "v4d/volume_sequence.h"

#include <unistd.h>

#include <cmath>
#include <string>

namespace v4d {

uint64_t effective_max_volume_bytes(const ReadOptions& options) {
  if (options.max_volume_bytes != 0) return options.max_volume_bytes;
  const long pages = ::sysconf(_SC_PHYS_PAGES), page_size = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page_size <= 0) return uint64_t{1} << 32;
  return static_cast<uint64_t>(pages) * static_cast<uint64_t>(page_size) / 4;
}

template <class F>
Status check_finite_as(const Volume& volume, uint32_t step) {
  const auto voxels = volume.voxels<F>();
  for (size_t i = 0; i < voxels.size(); ++i) {
    if (!std::isfinite(voxels[i])) {
      const Dims d = volume.dims();
      const uint64_t x = i % d.x, y = (i / d.x) % d.y, z = i / (uint64_t{d.x} * d.y);
      return Status(ErrorCode::kUnsupported,
                    std::string(std::isnan(voxels[i]) ? "NaN" : "infinite") + " voxel at (" +
                        std::to_string(x) + ", " + std::to_string(y) + ", " + std::to_string(z) +
                        ") of step " + std::to_string(step) +
                        ": v4d rejects non-finite f32 / f64 data unless allowed (ReadOptions::allow_non_finite, the tool's --allow-nonfinite)");
    }
  }
  return ok_status();
}

Status check_finite(const Volume& volume, uint32_t step, const ReadOptions& options) {
  if (options.allow_non_finite) return ok_status();
  if (volume.type() == VoxelType::kF32) return check_finite_as<float>(volume, step);
  if (volume.type() == VoxelType::kF64) return check_finite_as<double>(volume, step);
  return ok_status();
}

Result<std::unique_ptr<InMemorySequence>> InMemorySequence::create(VolumeInfo info,
                                                                   std::vector<Volume> steps) {
  V4D_RETURN_IF_ERROR(info.validate());
  V4D_RETURN_ERROR_IF(steps.size() > UINT32_MAX, ErrorCode::kLimitExceeded, "too many steps");
  for (const Volume& v : steps) {
    V4D_RETURN_ERROR_IF(v.dims() != info.dims || v.type() != info.type,
                        ErrorCode::kInvalidArgument,
                        "step is " + to_string(v.dims()) + " " + voxel_type_name(v.type()) +
                            ", sequence is " + to_string(info.dims) + " " +
                            voxel_type_name(info.type));
  }
  return std::unique_ptr<InMemorySequence>(new InMemorySequence(std::move(info), std::move(steps)));
}

Status InMemorySequence::read_step(uint32_t t, Volume& out) {
  V4D_RETURN_ERROR_IF(t >= steps_.size(), ErrorCode::kNotFound,
                      "step " + std::to_string(t) + " of " + std::to_string(steps_.size()));
  out = steps_[t];
  return ok_status();
}

Result<std::unique_ptr<InMemorySequence>> read_all(VolumeSequence& source) {
  std::vector<Volume> steps(source.step_count());
  for (uint32_t t = 0; t < source.step_count(); ++t) {
    V4D_RETURN_IF_ERROR(source.read_step(t, steps[t]));
  }
  return InMemorySequence::create(source.info(), std::move(steps));
}

}  // namespace v4d
