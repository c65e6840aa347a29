#include "v4d/volume.h"

#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

namespace v4d {

size_t voxel_size(VoxelType type) {
  switch (type) {
    case VoxelType::kU8: return 1;
    case VoxelType::kU16:
    case VoxelType::kI16: return 2;
    case VoxelType::kF32:
    case VoxelType::kI32:
    case VoxelType::kU32: return 4;
    case VoxelType::kF64: return 8;
  }
  return 0;
}

const char* voxel_type_name(VoxelType type) {
  switch (type) {
    case VoxelType::kU8: return "u8";
    case VoxelType::kU16: return "u16";
    case VoxelType::kI16: return "i16";
    case VoxelType::kF32: return "f32";
    case VoxelType::kI32: return "i32";
    case VoxelType::kU32: return "u32";
    case VoxelType::kF64: return "f64";
  }
  return "invalid";
}

bool is_valid_voxel_type(uint8_t raw) { return raw >= 1 && raw <= 7; }

bool is_integer_voxel_type(VoxelType type) { return type != VoxelType::kF32 && type != VoxelType::kF64; }

bool is_original_voxel_type(VoxelType type) { return static_cast<uint8_t>(type) <= 4; }

Result<VoxelType> parse_voxel_type(std::string_view name) {
  for (VoxelType t : kAllVoxelTypes) {
    if (name == voxel_type_name(t)) return t;
  }
  return Status(ErrorCode::kInvalidArgument, "unknown voxel type '" + std::string(name) +
                                                 "' (expected u8, u16, i16, f32, i32, u32 or f64)");
}

namespace {

// a − b as the rounded difference s and its rounding error e, a − b = s + e exactly (Knuth's
// TwoSum; e is meaningful only where s is finite).
struct ExactDifference {
  double s, e;
};
ExactDifference exact_difference(double a, double b) {
  const double s = a - b;
  const double bv = s - a;
  return {s, (a - (s - bv)) + (-b - bv)};
}

}  // namespace

double abs_difference_up(double a, double b) {
  const auto [s, e] = exact_difference(a, b);
  if (!std::isfinite(s)) return std::fabs(s);
  if (s >= 0) return e > 0 ? std::nextafter(s, std::numeric_limits<double>::infinity()) : s;
  return e < 0 ? std::nextafter(-s, std::numeric_limits<double>::infinity()) : -s;
}

bool within_max_abs(double a, double b, double bound) {
  const auto [s, e] = exact_difference(a, b);
  if (std::isnan(s)) return false;
  if (std::isinf(s)) return std::isinf(bound) && bound > 0;
  if (s >= 0) return s < bound || (s == bound && e <= 0);
  return -s < bound || (-s == bound && e >= 0);
}

namespace {
constexpr const char* kSpatialUnitNames[] = {"unknown", "m", "mm", "um"};
constexpr const char* kTimeUnitNames[] = {"unknown", "s", "ms", "us", "Hz", "ppm", "rad/s"};
}  // namespace

const char* spatial_unit_name(SpatialUnit unit) {
  auto i = static_cast<size_t>(unit);
  return i < std::size(kSpatialUnitNames) ? kSpatialUnitNames[i] : "invalid";
}
const char* time_unit_name(TimeUnit unit) {
  auto i = static_cast<size_t>(unit);
  return i < std::size(kTimeUnitNames) ? kTimeUnitNames[i] : "invalid";
}
Result<SpatialUnit> parse_spatial_unit(std::string_view name) {
  for (size_t i = 0; i < std::size(kSpatialUnitNames); ++i) {
    if (name == kSpatialUnitNames[i]) return static_cast<SpatialUnit>(i);
  }
  return Status(ErrorCode::kInvalidArgument, "unknown spatial unit '" + std::string(name) + "'");
}
Result<TimeUnit> parse_time_unit(std::string_view name) {
  for (size_t i = 0; i < std::size(kTimeUnitNames); ++i) {
    if (name == kTimeUnitNames[i]) return static_cast<TimeUnit>(i);
  }
  return Status(ErrorCode::kInvalidArgument, "unknown time unit '" + std::string(name) + "'");
}

std::string to_string(const Dims& dims) {
  return std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" + std::to_string(dims.z);
}

Affine scaling_affine(const std::array<double, 3>& spacing) {
  Affine a{};
  for (int i = 0; i < 3; ++i) a[i][i] = spacing[i];
  a[3][3] = 1.0;
  return a;
}

bool is_voxel_value(double v, VoxelType type) {
  switch (type) {
    case VoxelType::kU8: return v >= 0 && v <= 255 && v == std::floor(v);
    case VoxelType::kU16: return v >= 0 && v <= 65535 && v == std::floor(v);
    case VoxelType::kI16: return v >= -32768 && v <= 32767 && v == std::floor(v);
    case VoxelType::kF32:
      return std::isfinite(v) && std::fabs(v) <= std::numeric_limits<float>::max() &&
             static_cast<double>(static_cast<float>(v)) == v;
    case VoxelType::kI32: return v >= -2147483648.0 && v <= 2147483647.0 && v == std::floor(v);
    case VoxelType::kU32: return v >= 0 && v <= 4294967295.0 && v == std::floor(v);
    case VoxelType::kF64: return std::isfinite(v);
  }
  return false;
}

Status VolumeInfo::validate() const {
  V4D_RETURN_ERROR_IF(dims.x == 0 || dims.y == 0 || dims.z == 0, ErrorCode::kInvalidArgument,
                      "dims must be at least 1 on every axis, got " + to_string(dims));
  V4D_RETURN_ERROR_IF(!is_valid_voxel_type(static_cast<uint8_t>(type)),
                      ErrorCode::kInvalidArgument, "invalid voxel type");
  auto voxels = dims.checked_voxel_count();
  auto bytes = voxels ? checked_mul(*voxels, voxel_size(type)) : std::nullopt;
  V4D_RETURN_ERROR_IF(!bytes || *bytes > (uint64_t{1} << 62), ErrorCode::kLimitExceeded,
                      "dims " + to_string(dims) + " give a volume too large to address");
  V4D_RETURN_ERROR_IF(static_cast<size_t>(spatial_unit) >= std::size(kSpatialUnitNames) ||
                          static_cast<size_t>(time_unit) >= std::size(kTimeUnitNames),
                      ErrorCode::kInvalidArgument, "invalid spatial or time unit");
  for (double s : spacing) {
    V4D_RETURN_ERROR_IF(!std::isfinite(s) || s <= 0.0, ErrorCode::kInvalidArgument,
                        "voxel spacing must be finite and positive");
  }
  for (const auto& row : voxel_to_world) {
    for (double v : row) {
      V4D_RETURN_ERROR_IF(!std::isfinite(v), ErrorCode::kInvalidArgument,
                          "voxel-to-world affine has a non-finite entry");
    }
  }
  V4D_RETURN_ERROR_IF(!std::isfinite(time_step) || time_step < 0.0 || !std::isfinite(time_offset),
                      ErrorCode::kInvalidArgument, "time step must be finite and non-negative");
  V4D_RETURN_ERROR_IF(!std::isfinite(scale_slope) || !std::isfinite(scale_intercept),
                      ErrorCode::kInvalidArgument, "value scaling must be finite");
  return ok_status();
}

Volume::Volume(Dims dims, VoxelType type)
    : dims_(dims), type_(type), data_(dims.voxel_count() * voxel_size(type), uint8_t{0}) {}

Result<Volume> Volume::allocate(Dims dims, VoxelType type, uint64_t max_bytes) {
  V4D_RETURN_ERROR_IF(dims.x == 0 || dims.y == 0 || dims.z == 0, ErrorCode::kInvalidArgument,
                      "dims must be at least 1 on every axis, got " + to_string(dims));
  auto voxels = dims.checked_voxel_count();
  auto bytes = voxels ? checked_mul(*voxels, voxel_size(type)) : std::nullopt;
  if (!bytes || *bytes > max_bytes) {
    return Status(ErrorCode::kLimitExceeded,
                  "a " + to_string(dims) + " " + voxel_type_name(type) + " volume needs " +
                      (bytes ? std::to_string(*bytes) : std::string("more than 2^64")) +
                      " bytes, above the limit of " + std::to_string(max_bytes));
  }
  try {
    return Volume(dims, type);
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kLimitExceeded,
                  "out of memory allocating " + std::to_string(*bytes) + " bytes");
  }
}

void Volume::reshape(Dims dims, VoxelType type) {
  dims_ = dims;
  type_ = type;
  data_.resize(dims.voxel_count() * voxel_size(type));
}

double Volume::value_at(uint64_t i) const {
  return visit_voxel_type(type_, [&](auto tag) -> double {
    using T = decltype(tag);
    T v;
    std::memcpy(&v, data_.data() + i * sizeof(T), sizeof(T));
    return static_cast<double>(v);
  });
}

Status check_ned_voxel_type(VoxelType type) {
  V4D_RETURN_ERROR_IF(!is_original_voxel_type(type), ErrorCode::kInvalidArgument,
                      std::string("the NED error mode supports u8, u16, i16 and f32 voxels, not ") +
                          voxel_type_name(type) + ": encode them losslessly or with a max-abs bound");
  return ok_status();
}

void Volume::check_type(VoxelType requested) const {
  if (requested != type_) {
    std::fprintf(stderr, "v4d: Volume::voxels<%s>() on a %s volume\n", voxel_type_name(requested),
                 voxel_type_name(type_));
    std::abort();
  }
}

}  // namespace v4d
