// The volume model: what one time step of a 4D series is (VolumeInfo, Volume).
#ifndef V4D_VOLUME_H_
#define V4D_VOLUME_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "v4d/byte_buffer.h"
#include "v4d/checked_math.h"
#include "v4d/status.h"

namespace v4d {

// Stored voxel types. The numeric values are written into v4d files: never renumber.
// Codes 5..7 came with MVD 1.3 and DLLO 1.1.
enum class VoxelType : uint8_t { kU8 = 1, kU16 = 2, kI16 = 3, kF32 = 4, kI32 = 5, kU32 = 6, kF64 = 7 };
inline constexpr VoxelType kAllVoxelTypes[] = {VoxelType::kU8,  VoxelType::kU16, VoxelType::kI16, VoxelType::kF32,
                                               VoxelType::kI32, VoxelType::kU32, VoxelType::kF64};

size_t voxel_size(VoxelType type);           // bytes per voxel
const char* voxel_type_name(VoxelType type);  // "u8", "u16", "i16", "f32", "i32", "u32", "f64"
Result<VoxelType> parse_voxel_type(std::string_view name);
bool is_valid_voxel_type(uint8_t raw);
// u8, u16, i16, i32, u32 (not f32, f64).
bool is_integer_voxel_type(VoxelType type);
// The types of the first format versions (codes 1..4), which every mode (NED included) handles.
bool is_original_voxel_type(VoxelType type);
// Is `v` a value of the type: an integer in range, for f32 a finite binary32 value exactly, for
// f64 any finite double?
bool is_voxel_value(double v, VoxelType type);

// Whether |a − b| ≤ bound holds exactly, in real arithmetic (false when either is NaN): a
// max-abs check that double rounding cannot pass wrongly, as a plain fabs(a − b) ≤ bound can when
// a and b are doubles far apart in magnitude or beyond 2^53. For voxels of up to 32 bits the
// difference is exact in double and this is the plain check.
bool within_max_abs(double a, double b, double bound);
// |a − b| rounded up to a double: ≥ the exact difference, so `abs_difference_up(a, b) ≤ bound`
// implies within_max_abs(a, b, bound). NaN when either is NaN, +inf when the difference overflows.
double abs_difference_up(double a, double b);

template <VoxelType kType> struct VoxelTraits;
template <> struct VoxelTraits<VoxelType::kU8> { using type = uint8_t; };
template <> struct VoxelTraits<VoxelType::kU16> { using type = uint16_t; };
template <> struct VoxelTraits<VoxelType::kI16> { using type = int16_t; };
template <> struct VoxelTraits<VoxelType::kF32> { using type = float; };
template <> struct VoxelTraits<VoxelType::kI32> { using type = int32_t; };
template <> struct VoxelTraits<VoxelType::kU32> { using type = uint32_t; };
template <> struct VoxelTraits<VoxelType::kF64> { using type = double; };

// Calls fn(T{}) with T the C++ type of `type`: one generic body serves every voxel type.
template <class Fn>
decltype(auto) visit_voxel_type(VoxelType type, Fn&& fn) {
  switch (type) {
    case VoxelType::kU8: return fn(uint8_t{});
    case VoxelType::kU16: return fn(uint16_t{});
    case VoxelType::kI16: return fn(int16_t{});
    case VoxelType::kI32: return fn(int32_t{});
    case VoxelType::kU32: return fn(uint32_t{});
    case VoxelType::kF64: return fn(double{});
    case VoxelType::kF32: break;
  }
  return fn(float{});
}

template <class T>
constexpr VoxelType voxel_type_of() {
  if constexpr (std::is_same_v<T, uint8_t>) return VoxelType::kU8;
  else if constexpr (std::is_same_v<T, uint16_t>) return VoxelType::kU16;
  else if constexpr (std::is_same_v<T, int16_t>) return VoxelType::kI16;
  else if constexpr (std::is_same_v<T, int32_t>) return VoxelType::kI32;
  else if constexpr (std::is_same_v<T, uint32_t>) return VoxelType::kU32;
  else if constexpr (std::is_same_v<T, double>) return VoxelType::kF64;
  else {
    static_assert(std::is_same_v<T, float>, "v4d voxels are u8, u16, i16, f32, i32, u32 or f64");
    return VoxelType::kF32;
  }
}

// Units as NIfTI codes them (xyzt_units), so headers survive a round trip.
enum class SpatialUnit : uint8_t { kUnknown = 0, kMetre = 1, kMillimetre = 2, kMicrometre = 3 };
enum class TimeUnit : uint8_t {
  kUnknown = 0, kSecond = 1, kMillisecond = 2, kMicrosecond = 3, kHertz = 4, kPpm = 5,
  kRadianPerSecond = 6,
};
const char* spatial_unit_name(SpatialUnit unit);  // "unknown", "m", "mm", "um"
const char* time_unit_name(TimeUnit unit);        // "unknown", "s", "ms", "us", "Hz", "ppm", "rad/s"
Result<SpatialUnit> parse_spatial_unit(std::string_view name);
Result<TimeUnit> parse_time_unit(std::string_view name);

// Volume resolution in voxels. Every axis is at least 1.
struct Dims {
  uint32_t x = 1, y = 1, z = 1;
  // x·y·z, or nullopt when it does not fit in 64 bits (possible: three 32-bit factors).
  std::optional<uint64_t> checked_voxel_count() const { return checked_product({x, y, z}); }
  // x·y·z for dims already validated (VolumeInfo::validate, Volume::allocate).
  uint64_t voxel_count() const { return uint64_t{x} * y * z; }
  friend bool operator==(const Dims&, const Dims&) = default;
};
std::string to_string(const Dims& dims);  // "128x96x24"

// Row-major 4×4 matrix mapping voxel index (i, j, k, 1) to world coordinates (x, y, z, 1).
using Affine = std::array<std::array<double, 4>, 4>;
Affine scaling_affine(const std::array<double, 3>& spacing);
inline constexpr Affine kIdentityAffine = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};

// Geometry and meaning of every volume of a sequence. Everything here survives a round trip
// through v4d files and through NIfTI.
struct VolumeInfo {
  Dims dims;
  VoxelType type = VoxelType::kU16;
  std::array<double, 3> spacing = {1.0, 1.0, 1.0};  // voxel size in spatial_unit (finite, > 0)
  SpatialUnit spatial_unit = SpatialUnit::kMillimetre;
  Affine voxel_to_world = kIdentityAffine;
  double time_step = 1.0;    // time between volumes (NIfTI's TR) in time_unit; 0 = unknown
  TimeUnit time_unit = TimeUnit::kSecond;
  double time_offset = 0.0;  // time of the first volume (NIfTI's toffset)
  // Physical value = scale_slope * stored + scale_intercept. A slope of 0 means "no scaling",
  // as in NIfTI: the stored values are the physical values.
  double scale_slope = 0.0;
  double scale_intercept = 0.0;
  // Free-form key/value metadata, kept sorted so files are deterministic. Keys starting with
  // "nifti." carry NIfTI header fields that have no place above (qform, intent, descrip ...).
  std::map<std::string, std::string> metadata;

  uint64_t volume_bytes() const { return dims.voxel_count() * voxel_size(type); }
  // Checks dims ≥ 1 with a byte size that fits in 63 bits, a known voxel type, finite positive
  // spacing, a finite affine and scaling.
  Status validate() const;
  friend bool operator==(const VolumeInfo&, const VolumeInfo&) = default;
};

// One time step: dims × voxel type, contiguous, x fastest, then y, then z.
class Volume {
 public:
  Volume() = default;
  // Zero-filled. Use allocate() when dims come from untrusted input.
  Volume(Dims dims, VoxelType type);
  // Like the constructor, but refuses (kLimitExceeded) volumes above max_bytes instead of
  // throwing std::bad_alloc.
  static Result<Volume> allocate(Dims dims, VoxelType type, uint64_t max_bytes);

  Dims dims() const { return dims_; }
  VoxelType type() const { return type_; }
  uint64_t voxel_count() const { return dims_.voxel_count(); }
  size_t byte_size() const { return data_.size(); }
  std::span<uint8_t> bytes() { return data_; }
  std::span<const uint8_t> bytes() const { return data_; }

  // Typed view; T must match type() (checked, kInternal-style abort otherwise).
  template <class T> std::span<T> voxels() {
    check_type(voxel_type_of<T>());
    return {reinterpret_cast<T*>(data_.data()), static_cast<size_t>(voxel_count())};
  }
  template <class T> std::span<const T> voxels() const {
    check_type(voxel_type_of<T>());
    return {reinterpret_cast<const T*>(data_.data()), static_cast<size_t>(voxel_count())};
  }
  // Linear index of voxel (x, y, z).
  uint64_t index(uint32_t x, uint32_t y, uint32_t z) const {
    return (uint64_t{z} * dims_.y + y) * dims_.x + x;
  }
  // Value of voxel i as a double (slow path for tests and tools).
  double value_at(uint64_t i) const;

  // Re-shapes in place, keeping the allocation when it is large enough; contents are unspecified.
  void reshape(Dims dims, VoxelType type);

  friend bool operator==(const Volume&, const Volume&) = default;

 private:
  void check_type(VoxelType requested) const;

  Dims dims_{0, 0, 0};
  VoxelType type_ = VoxelType::kU8;
  ByteBuffer data_;  // reshape() leaves new bytes uninitialized: its callers overwrite them
};

// The error modes that handle a voxel type: NED evaluates its bound from sums of squares in
// double, which cannot hold it exactly for i32, u32 and f64 values: those types are lossless or
// max-abs only. kInvalidArgument naming the type for those; callers check it for NED alone.
Status check_ned_voxel_type(VoxelType type);

}  // namespace v4d

#endif  // V4D_VOLUME_H_
