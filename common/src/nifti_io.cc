#include "v4d/nifti_io.h"

#include <nifti2_io.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>

#include "gzip_stream.h"
#include "v4d/atomic_file.h"
#include "v4d/checked_math.h"

namespace v4d {
namespace {

// libnifti prints its own complaints to stderr at debug level ≥ 1; v4d reports errors itself.
void quiet_libnifti() {
  static std::once_flag once;
  std::call_once(once, [] { nifti_set_debug_level(0); });
}

struct NiftiImageDeleter {
  void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};
using NiftiImagePtr = std::unique_ptr<nifti_image, NiftiImageDeleter>;

Result<VoxelType> voxel_type_from_nifti(int64_t datatype) {
  switch (datatype) {
    case DT_UINT8: return VoxelType::kU8;
    case DT_UINT16: return VoxelType::kU16;
    case DT_INT16: return VoxelType::kI16;
    case DT_FLOAT32: return VoxelType::kF32;
    case DT_INT32: return VoxelType::kI32;
    case DT_UINT32: return VoxelType::kU32;
    case DT_FLOAT64: return VoxelType::kF64;
    default: break;
  }
  const char* name = nifti_datatype_string(static_cast<int>(datatype));
  return Status(ErrorCode::kUnsupported,
                "NIfTI datatype " + std::string(name ? name : "?") + " (code " +
                    std::to_string(datatype) + ") is not supported; v4d reads UINT8, INT16, "
                    "UINT16, INT32, UINT32, FLOAT32 and FLOAT64",
                70, "datatype");
}

int nifti_datatype_of(VoxelType type) {
  switch (type) {
    case VoxelType::kU8: return DT_UINT8;
    case VoxelType::kU16: return DT_UINT16;
    case VoxelType::kI16: return DT_INT16;
    case VoxelType::kF32: return DT_FLOAT32;
    case VoxelType::kI32: return DT_INT32;
    case VoxelType::kU32: return DT_UINT32;
    case VoxelType::kF64: return DT_FLOAT64;
  }
  return DT_UNKNOWN;
}

// The header as stored, in native byte order. libnifti's nifti_image drops what v4d keeps from
// here: the qform parameters when qform_code is 0, the last byte of descrip, aux_file and
// intent_name, and NIfTI-1's unused data_type and db_name.
struct RawHeader {
  int version = 1;
  nifti_1_header n1{};
  nifti_2_header n2{};
};

// Validates the raw header that libnifti parsed (but did not check) before anything is allocated:
// libnifti itself would multiply hostile dims without overflow checks.
Result<RawHeader> validate_raw_header(const std::filesystem::path& path, const ReadOptions& options) {
  // For an uncompressed single file, the size tells "truncated" apart from "corrupt".
  const bool single_uncompressed = path.extension() == ".nii";
  const int64_t file_size = single_uncompressed ? nifti_get_filesize(path.c_str()) : -1;
  V4D_RETURN_ERROR_IF(single_uncompressed && file_size < 348, ErrorCode::kTruncated,
                      "file is " + std::to_string(file_size) +
                          " bytes; a NIfTI-1 header alone needs 348",
                      file_size);
  RawHeader header;
  void* raw = nifti_read_header(path.c_str(), &header.version, 0);
  V4D_RETURN_ERROR_IF(raw == nullptr, ErrorCode::kCorrupt,
                      "not a readable NIfTI header (too short, bad sizeof_hdr or magic)", 0,
                      "sizeof_hdr");
  int64_t dim[8];
  int64_t datatype;
  int64_t intent_code;
  int64_t vox_offset;
  // Field offsets, for the messages: NIfTI-1 dim at 40 (int16), NIfTI-2 dim at 16 (int64).
  const int version = header.version;
  const int64_t dim_offset = version == 2 ? 16 : 40, dim_size = version == 2 ? 8 : 2;
  if (version == 2) {
    nifti_2_header& h = header.n2;
    std::memcpy(&h, raw, sizeof(h));
    // The other byte order (NIfTI's own test).
    if (h.dim[0] < 1 || h.dim[0] > 7) swap_nifti_header(&h, 2);
    std::copy(h.dim, h.dim + 8, dim);
    datatype = h.datatype;
    intent_code = h.intent_code;
    vox_offset = std::max<int64_t>(h.vox_offset, 544);
  } else {
    nifti_1_header& h = header.n1;
    std::memcpy(&h, raw, sizeof(h));
    if (h.dim[0] < 1 || h.dim[0] > 7) swap_nifti_header(&h, version == 0 ? 0 : 1);
    std::copy(h.dim, h.dim + 8, dim);
    datatype = h.datatype;
    intent_code = version == 1 ? h.intent_code : 0;  // Analyze 7.5 has no intent
    // Like libnifti: a single file's data starts no earlier than byte 352.
    vox_offset = std::isfinite(h.vox_offset) && h.vox_offset > 352 && h.vox_offset < 1e15
                     ? static_cast<int64_t>(h.vox_offset)
                     : 352;
  }
  std::free(raw);
  // CIFTI-2 keeps its matrices in NIfTI-2 files with intent codes 3000..3099 (the CIFTI-2 spec's
  // NIFTI_INTENT_CONNECTIVITY_* codes): say so, rather than what its dims break.
  V4D_RETURN_ERROR_IF(intent_code >= 3000 && intent_code <= 3099, ErrorCode::kUnsupported,
                      "a CIFTI-2 file (intent code " + std::to_string(intent_code) +
                          "): v4d reads NIfTI volumes, not CIFTI matrices",
                      version == 2 ? 504 : 68, "intent_code");
  V4D_RETURN_ERROR_IF(dim[0] < 1 || dim[0] > 7, ErrorCode::kCorrupt,
                      "dim[0] = " + std::to_string(dim[0]) + ": the number of dims must be 1..7",
                      dim_offset, "dim[0]");
  uint64_t voxels = 1;
  for (int i = 1; i <= dim[0]; ++i) {
    const int64_t off = dim_offset + i * dim_size;
    const std::string field = "dim[" + std::to_string(i) + "]";
    V4D_RETURN_ERROR_IF(dim[i] < 1, ErrorCode::kCorrupt,
                        field + " = " + std::to_string(dim[i]) + ": every dim must be at least 1",
                        off, field);
    V4D_RETURN_ERROR_IF(i >= 5 && dim[i] > 1, ErrorCode::kUnsupported,
                        field + " = " + std::to_string(dim[i]) +
                            ": v4d reads 3D and 4D data only (dims 5..7 must be 1)",
                        off, field);
    V4D_RETURN_ERROR_IF(dim[i] > int64_t{UINT32_MAX}, ErrorCode::kLimitExceeded,
                        field + " = " + std::to_string(dim[i]) + " exceeds 2^32 - 1", off, field);
    if (i <= 3) {
      auto next = checked_mul(voxels, static_cast<uint64_t>(dim[i]));
      V4D_RETURN_ERROR_IF(!next, ErrorCode::kLimitExceeded,
                          "dims multiply to more than 2^64 voxels", dim_offset, "dim");
      voxels = *next;
    }
  }
  V4D_ASSIGN_OR_RETURN(VoxelType type, voxel_type_from_nifti(datatype));
  auto bytes = checked_mul(voxels, voxel_size(type));
  const uint64_t limit = effective_max_volume_bytes(options);
  V4D_RETURN_ERROR_IF(!bytes || *bytes > limit, ErrorCode::kLimitExceeded,
                      "one volume needs " + (bytes ? std::to_string(*bytes) : "over 2^64") +
                          " bytes, above the limit of " + std::to_string(limit),
                      dim_offset, "dim");
  if (single_uncompressed) {
    const uint64_t steps = dim[0] >= 4 ? static_cast<uint64_t>(dim[4]) : 1;
    auto data = checked_mul(*bytes, steps);
    auto end = data ? checked_add(*data, static_cast<uint64_t>(vox_offset)) : std::nullopt;
    V4D_RETURN_ERROR_IF(!end, ErrorCode::kLimitExceeded, "data size overflows 64 bits",
                        dim_offset, "dim");
    V4D_RETURN_ERROR_IF(static_cast<uint64_t>(file_size) < *end, ErrorCode::kTruncated,
                        "the header declares " + std::to_string(steps) +
                            " volumes ending at byte " + std::to_string(*end) +
                            ", the file is " + std::to_string(file_size) + " bytes",
                        file_size, "vox_offset");
  }
  return header;
}

// Shortest decimal text that reads back to the same double.
std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

Result<double> metadata_double(const VolumeInfo& info, const std::string& key, double fallback) {
  auto it = info.metadata.find(key);
  if (it == info.metadata.end()) return fallback;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(it->second.c_str(), &end);
  V4D_RETURN_ERROR_IF(end == it->second.c_str() || *end != '\0' || errno == ERANGE,
                      ErrorCode::kInvalidArgument,
                      "metadata '" + key + "' = '" + it->second + "' is not a number");
  return v;
}

// NIfTI unit codes, indexed by our enums (whose values follow NIfTI's order). Codes not listed
// read as kUnknown, as NIfTI says to treat them.
constexpr int kNiftiSpatialUnits[] = {NIFTI_UNITS_UNKNOWN, NIFTI_UNITS_METER, NIFTI_UNITS_MM,
                                      NIFTI_UNITS_MICRON};
constexpr int kNiftiTimeUnits[] = {NIFTI_UNITS_UNKNOWN, NIFTI_UNITS_SEC, NIFTI_UNITS_MSEC,
                                   NIFTI_UNITS_USEC,    NIFTI_UNITS_HZ,  NIFTI_UNITS_PPM,
                                   NIFTI_UNITS_RADS};

template <class Unit, size_t N>
Unit unit_from_nifti(int code, const int (&codes)[N]) {
  for (size_t i = 0; i < N; ++i) {
    if (codes[i] == code) return static_cast<Unit>(i);
  }
  return Unit::kUnknown;
}

// The numeric header fields kept in metadata, each with its place in nifti_image. The qform
// parameters are always kept; the rest only when they differ from 0.
struct NumericField {
  const char* key;
  double nifti_image::*member;
  bool always;
};
constexpr NumericField kNumericFields[] = {
    {"nifti.quatern_b", &nifti_image::quatern_b, true},
    {"nifti.quatern_c", &nifti_image::quatern_c, true},
    {"nifti.quatern_d", &nifti_image::quatern_d, true},
    {"nifti.qoffset_x", &nifti_image::qoffset_x, true},
    {"nifti.qoffset_y", &nifti_image::qoffset_y, true},
    {"nifti.qoffset_z", &nifti_image::qoffset_z, true},
    {"nifti.qfac", &nifti_image::qfac, true},
    {"nifti.cal_min", &nifti_image::cal_min, false},
    {"nifti.cal_max", &nifti_image::cal_max, false},
    {"nifti.slice_duration", &nifti_image::slice_duration, false},
    {"nifti.intent_p1", &nifti_image::intent_p1, false},
    {"nifti.intent_p2", &nifti_image::intent_p2, false},
    {"nifti.intent_p3", &nifti_image::intent_p3, false},
};
struct IntField {
  const char* key;
  int nifti_image::*member;
  bool always;
};
constexpr IntField kIntFields[] = {
    {"nifti.qform_code", &nifti_image::qform_code, true},
    {"nifti.sform_code", &nifti_image::sform_code, true},
    {"nifti.intent_code", &nifti_image::intent_code, false},
    {"nifti.slice_code", &nifti_image::slice_code, false},
    {"nifti.freq_dim", &nifti_image::freq_dim, false},
    {"nifti.phase_dim", &nifti_image::phase_dim, false},
    {"nifti.slice_dim", &nifti_image::slice_dim, false},
};

// NIfTI extensions: v4d's own metadata (keys outside "nifti.") travels as one comment extension
// whose text is this prefix and a JSON object; any other extension is kept verbatim as
// "nifti.extension.NNN" = "<ecode>:<hex bytes>".
constexpr std::string_view kMetadataPrefix = "v4d-metadata ";
constexpr std::string_view kExtensionKey = "nifti.extension.";

std::string to_hex(const char* data, size_t n) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out(2 * n, '0');
  for (size_t i = 0; i < n; ++i) {
    const auto b = static_cast<uint8_t>(data[i]);
    out[2 * i] = kDigits[b >> 4];
    out[2 * i + 1] = kDigits[b & 15];
  }
  return out;
}

Result<std::string> from_hex(std::string_view hex) {
  auto digit = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
  };
  V4D_RETURN_ERROR_IF(hex.size() % 2 != 0, ErrorCode::kInvalidArgument, "odd-length hex data");
  std::string out(hex.size() / 2, '\0');
  for (size_t i = 0; i < out.size(); ++i) {
    const int hi = digit(hex[2 * i]), lo = digit(hex[2 * i + 1]);
    V4D_RETURN_ERROR_IF(hi < 0 || lo < 0, ErrorCode::kInvalidArgument, "bad hex digit");
    out[i] = static_cast<char>(hi * 16 + lo);
  }
  return out;
}

void read_extensions(const nifti_image& nim, std::map<std::string, std::string>& md) {
  int kept = 0;
  for (int i = 0; i < nim.num_ext; ++i) {
    const nifti1_extension& ext = nim.ext_list[i];
    const size_t len = ext.esize > 8 ? static_cast<size_t>(ext.esize - 8) : 0;
    const std::string_view data(ext.edata, ext.edata ? len : 0);
    if (ext.ecode == NIFTI_ECODE_COMMENT && data.starts_with(kMetadataPrefix)) {
      const auto text = data.substr(kMetadataPrefix.size());
      const auto j = nlohmann::json::parse(text.begin(), std::find(text.begin(), text.end(), '\0'),
                                           nullptr, false);
      if (j.is_object()) {
        for (const auto& [key, value] : j.items()) {
          if (value.is_string() && !key.starts_with("nifti.")) md[key] = value.get<std::string>();
        }
        continue;
      }
    }
    char key[32];
    std::snprintf(key, sizeof(key), "%s%03d", kExtensionKey.data(), kept++);
    md[key] = std::to_string(ext.ecode) + ":" + to_hex(data.data(), data.size());
  }
}

Status write_extensions(const VolumeInfo& info, nifti_image& nim) {
  nlohmann::json own = nlohmann::json::object();
  for (const auto& [key, value] : info.metadata) {
    if (key.starts_with(kExtensionKey)) {
      const size_t colon = value.find(':');
      V4D_RETURN_ERROR_IF(colon == std::string::npos, ErrorCode::kInvalidArgument,
                          "metadata '" + key + "' must be <ecode>:<hex>");
      V4D_ASSIGN_OR_RETURN(std::string data, from_hex(std::string_view(value).substr(colon + 1)));
      const int code = std::atoi(value.substr(0, colon).c_str());
      V4D_RETURN_ERROR_IF(data.size() > (1u << 30) ||
                              nifti_add_extension(&nim, data.data(), static_cast<int>(data.size()),
                                                  code) != 0,
                          ErrorCode::kInvalidArgument, "libnifti refused extension '" + key + "'");
    } else if (!key.starts_with("nifti.")) {
      own[key] = value;
    }
  }
  if (!own.empty()) {
    const std::string text = std::string(kMetadataPrefix) + own.dump();
    V4D_RETURN_ERROR_IF(nifti_add_extension(&nim, text.data(), static_cast<int>(text.size()),
                                            NIFTI_ECODE_COMMENT) != 0,
                        ErrorCode::kInternal, "libnifti refused the metadata extension");
  }
  return ok_status();
}

// A fixed-size header string is kept as "nifti.NAME" text when it is printable ASCII up to its
// first NUL with only NULs after it (what nearly every writer stores); otherwise as
// "nifti.NAME.hex", every byte up to the last non-NUL one, so that it comes back byte for byte.
constexpr std::string_view kHexSuffix = ".hex";

void keep_fixed_string(std::map<std::string, std::string>& md, const std::string& key,
                       const char* chars, size_t capacity) {
  const size_t text = strnlen(chars, capacity);
  size_t used = capacity;
  while (used > 0 && chars[used - 1] == '\0') --used;
  const bool printable = std::all_of(chars, chars + text, [](char c) { return c >= 0x20 && c < 0x7f; });
  if (printable && used == text) {
    if (text > 0) md[key] = std::string(chars, text);
  } else {
    md[key + std::string(kHexSuffix)] = to_hex(chars, used);
  }
}

// The bytes keep_fixed_string kept, zero-padded to `capacity`; text longer than the field is cut.
Status restore_fixed_string(const VolumeInfo& info, const std::string& key, char* dst,
                            size_t capacity) {
  std::memset(dst, 0, capacity);
  const auto& md = info.metadata;
  if (auto it = md.find(key + std::string(kHexSuffix)); it != md.end()) {
    auto bytes = from_hex(it->second);
    V4D_RETURN_ERROR_IF(!bytes.ok() || bytes->size() > capacity, ErrorCode::kInvalidArgument,
                        "metadata '" + it->first + "' must be at most " + std::to_string(capacity) +
                            " bytes of hex");
    std::memcpy(dst, bytes->data(), bytes->size());
  } else if (auto text = md.find(key); text != md.end()) {
    std::memcpy(dst, text->second.data(), std::min(capacity, text->second.size()));
  }
  return ok_status();
}

// The header fields libnifti's nifti_image loses, read from the header as stored: the qform
// parameters and codes whatever qform_code says (libnifti zeroes the parameters when it is 0 or
// less), the sform rows when sform_code is 0, and the fixed strings whole.
template <class Header>
void keep_stored_fields(const Header& h, std::map<std::string, std::string>& md) {
  md["nifti.qform_code"] = std::to_string(h.qform_code);
  md["nifti.sform_code"] = std::to_string(h.sform_code);
  md["nifti.quatern_b"] = format_double(h.quatern_b);
  md["nifti.quatern_c"] = format_double(h.quatern_c);
  md["nifti.quatern_d"] = format_double(h.quatern_d);
  md["nifti.qoffset_x"] = format_double(h.qoffset_x);
  md["nifti.qoffset_y"] = format_double(h.qoffset_y);
  md["nifti.qoffset_z"] = format_double(h.qoffset_z);
  md["nifti.qfac"] = format_double(h.pixdim[0]);  // as stored: nibabel reads 0 as 1, so does v4d
  if (h.sform_code <= 0) {
    std::string srow;
    for (const auto* row : {h.srow_x, h.srow_y, h.srow_z}) {
      for (int c = 0; c < 4; ++c) srow += (srow.empty() ? "" : " ") + format_double(row[c]);
    }
    md["nifti.srow"] = srow;
  }
  keep_fixed_string(md, "nifti.descrip", h.descrip, sizeof(h.descrip));
  keep_fixed_string(md, "nifti.aux_file", h.aux_file, sizeof(h.aux_file));
  keep_fixed_string(md, "nifti.intent_name", h.intent_name, sizeof(h.intent_name));
  if constexpr (std::is_same_v<Header, nifti_1_header>) {
    keep_fixed_string(md, "nifti.data_type", h.data_type, sizeof(h.data_type));
    keep_fixed_string(md, "nifti.db_name", h.db_name, sizeof(h.db_name));
  }
}

// Writes back into the header libnifti built what keep_stored_fields kept, and the qform
// parameters v4d computed when there was nothing to keep.
template <class Header>
Status restore_stored_fields(const VolumeInfo& info, const nifti_image& nim, Header& h) {
  using Real = std::remove_reference_t<decltype(h.quatern_b)>;
  h.qform_code = static_cast<decltype(h.qform_code)>(nim.qform_code);
  h.sform_code = static_cast<decltype(h.sform_code)>(nim.sform_code);
  h.quatern_b = static_cast<Real>(nim.quatern_b);
  h.quatern_c = static_cast<Real>(nim.quatern_c);
  h.quatern_d = static_cast<Real>(nim.quatern_d);
  h.qoffset_x = static_cast<Real>(nim.qoffset_x);
  h.qoffset_y = static_cast<Real>(nim.qoffset_y);
  h.qoffset_z = static_cast<Real>(nim.qoffset_z);
  h.pixdim[0] = static_cast<Real>(nim.qfac);
  if (nim.sform_code <= 0 && info.metadata.contains("nifti.srow")) {
    for (int c = 0; c < 4; ++c) {
      h.srow_x[c] = static_cast<Real>(nim.sto_xyz.m[0][c]);
      h.srow_y[c] = static_cast<Real>(nim.sto_xyz.m[1][c]);
      h.srow_z[c] = static_cast<Real>(nim.sto_xyz.m[2][c]);
    }
  }
  // libnifti writes the calibration only when cal_max > cal_min.
  h.cal_min = static_cast<Real>(nim.cal_min);
  h.cal_max = static_cast<Real>(nim.cal_max);
  V4D_RETURN_IF_ERROR(restore_fixed_string(info, "nifti.descrip", h.descrip, sizeof(h.descrip)));
  V4D_RETURN_IF_ERROR(restore_fixed_string(info, "nifti.aux_file", h.aux_file, sizeof(h.aux_file)));
  V4D_RETURN_IF_ERROR(
      restore_fixed_string(info, "nifti.intent_name", h.intent_name, sizeof(h.intent_name)));
  if constexpr (std::is_same_v<Header, nifti_1_header>) {
    V4D_RETURN_IF_ERROR(
        restore_fixed_string(info, "nifti.data_type", h.data_type, sizeof(h.data_type)));
    V4D_RETURN_IF_ERROR(restore_fixed_string(info, "nifti.db_name", h.db_name, sizeof(h.db_name)));
  }
  return ok_status();
}

Result<VolumeInfo> info_from_nifti(const nifti_image& nim, const RawHeader& stored) {
  VolumeInfo info;
  info.dims = Dims{static_cast<uint32_t>(nim.nx), static_cast<uint32_t>(nim.ny),
                   static_cast<uint32_t>(nim.nz)};
  V4D_ASSIGN_OR_RETURN(info.type, voxel_type_from_nifti(nim.datatype));
  info.spacing = {nim.dx, nim.dy, nim.dz};
  for (int i = 0; i < 3; ++i) {
    const std::string field = "pixdim[" + std::to_string(i + 1) + "]";
    V4D_RETURN_ERROR_IF(!std::isfinite(info.spacing[i]) || info.spacing[i] <= 0,
                        ErrorCode::kCorrupt,
                        field + " = " + format_double(info.spacing[i]) +
                            ": voxel spacing must be finite and positive",
                        -1, field);
  }
  info.spatial_unit = unit_from_nifti<SpatialUnit>(nim.xyz_units, kNiftiSpatialUnits);
  info.time_unit = unit_from_nifti<TimeUnit>(nim.time_units, kNiftiTimeUnits);
  info.time_step = nim.dt;
  V4D_RETURN_ERROR_IF(!std::isfinite(nim.dt) || nim.dt < 0, ErrorCode::kCorrupt,
                      "pixdim[4] = " + format_double(nim.dt) +
                          ": time step must be finite and non-negative",
                      -1, "pixdim[4]");
  info.time_offset = nim.toffset;
  info.scale_slope = nim.scl_slope;  // libnifti already maps non-finite slopes to 0 (no scaling)
  info.scale_intercept = nim.scl_inter;
  const nifti_dmat44& m = nim.sform_code > 0 ? nim.sto_xyz : nim.qto_xyz;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) info.voxel_to_world[r][c] = m.m[r][c];
  }

  auto& md = info.metadata;
  md["nifti.version"] = std::to_string(stored.version == 2 ? 2 : 1);
  md["nifti.ndim"] = std::to_string(std::min<int64_t>(nim.ndim, 4));
  for (const auto& f : kNumericFields) {
    if (f.always || nim.*f.member != 0) md[f.key] = format_double(nim.*f.member);
  }
  for (const auto& f : kIntFields) {
    if (f.always || nim.*f.member != 0) md[f.key] = std::to_string(nim.*f.member);
  }
  if (nim.slice_start != 0) md["nifti.slice_start"] = std::to_string(nim.slice_start);
  if (nim.slice_end != 0) md["nifti.slice_end"] = std::to_string(nim.slice_end);
  if (stored.version == 2) {
    keep_stored_fields(stored.n2, md);
  } else if (stored.version == 1) {  // not Analyze 7.5, whose bytes there mean other things
    keep_stored_fields(stored.n1, md);
  }
  read_extensions(nim, md);
  V4D_RETURN_IF_ERROR(info.validate());
  return info;
}

class NiftiSequence final : public VolumeSequence {
 public:
  NiftiSequence(NiftiImagePtr nim, znzFile file, VolumeInfo info, uint32_t steps,
                int64_t data_offset, int64_t file_size, ReadOptions options)
      : nim_(std::move(nim)), file_(file), info_(std::move(info)), steps_(steps),
        data_offset_(data_offset), file_size_(file_size), options_(options) {}
  ~NiftiSequence() override {
    if (!znz_isnull(file_)) znzclose(file_);
  }

  const VolumeInfo& info() const override { return info_; }
  uint32_t step_count() const override { return steps_; }

  Status read_step(uint32_t t, Volume& out) override {
    V4D_RETURN_ERROR_IF(t >= steps_, ErrorCode::kNotFound,
                        "step " + std::to_string(t) + " of " + std::to_string(steps_));
    const uint64_t volume_bytes = info_.volume_bytes();
    const int64_t offset = data_offset_ + static_cast<int64_t>(t * volume_bytes);
    if (t != next_step_) {
      V4D_RETURN_ERROR_IF(znzseek(file_, offset, SEEK_SET) < 0, ErrorCode::kTruncated,
                          "cannot seek to step " + std::to_string(t), offset);
    }
    next_step_ = UINT32_MAX;  // unknown position until this read completes
    out.reshape(info_.dims, info_.type);
    uint8_t* dst = out.bytes().data();
    size_t done = 0;
    while (done < volume_bytes) {
      const size_t want = std::min<uint64_t>(volume_bytes - done, size_t{1} << 30);
      const size_t got = znzread(dst + done, 1, want, file_);
      done += got;
      if (got < want) break;
    }
    V4D_RETURN_ERROR_IF(done != volume_bytes, ErrorCode::kTruncated,
                        "data of step " + std::to_string(t) + " ends after " +
                            std::to_string(done) + " of " + std::to_string(volume_bytes) +
                            " bytes" +
                            (file_size_ >= 0 ? " (file is " + std::to_string(file_size_) + " bytes)"
                                             : std::string()),
                        offset + static_cast<int64_t>(done));
    if (nim_->byteorder != nifti_short_order() && nim_->swapsize > 1) {
      nifti_swap_Nbytes(static_cast<int64_t>(out.voxel_count()), nim_->swapsize, dst);
    }
    next_step_ = t + 1;
    return check_finite(out, t, options_);
  }

 private:
  NiftiImagePtr nim_;
  znzFile file_;
  VolumeInfo info_;
  uint32_t steps_;
  int64_t data_offset_;
  int64_t file_size_;  // -1 when compressed
  ReadOptions options_;
  uint32_t next_step_ = 0;
};

}  // namespace

Result<std::unique_ptr<VolumeSequence>> open_nifti(const std::filesystem::path& path,
                                                   const ReadOptions& options) {
  quiet_libnifti();
  std::error_code ec;
  V4D_RETURN_ERROR_IF(std::filesystem::is_directory(path, ec), ErrorCode::kInvalidArgument,
                      "'" + path.string() + "' is a directory, not a NIfTI file");
  V4D_RETURN_ERROR_IF(!std::filesystem::exists(path, ec), ErrorCode::kNotFound,
                      "no such file '" + path.string() + "'");
  V4D_RETURN_ERROR_IF(!std::filesystem::is_regular_file(path, ec), ErrorCode::kInvalidArgument,
                      "'" + path.string() + "' is not a regular file");
  const std::string where = "'" + path.string() + "'";
  auto stored = validate_raw_header(path, options);
  if (!stored.ok()) return stored.status().with_context(where);
  NiftiImagePtr nim(nifti_image_read(path.c_str(), 0));
  V4D_RETURN_ERROR_IF(!nim, ErrorCode::kCorrupt, where + ": libnifti rejected the header", 0);
  auto info = info_from_nifti(*nim, *stored);
  if (!info.ok()) return info.status().with_context(where);
  const uint32_t steps = nim->ndim >= 4 ? static_cast<uint32_t>(nim->nt) : 1;
  const auto checked_total = checked_mul(info->volume_bytes(), steps);
  V4D_RETURN_ERROR_IF(!checked_total || *checked_total > uint64_t{INT64_MAX} / 2,
                      ErrorCode::kLimitExceeded, where + ": data size overflows 64 bits", 40, "dim");
  const uint64_t total = *checked_total;
  const bool compressed = nifti_is_gzfile(nim->iname) != 0;
  int64_t file_size = -1;
  if (!compressed) {
    file_size = nifti_get_filesize(nim->iname);
    // A .hdr whose .img is not there (libnifti still names the .img it looked for).
    V4D_RETURN_ERROR_IF(file_size < 0, ErrorCode::kNotFound,
                        where + ": its data file '" + std::string(nim->iname) + "' is missing");
    const int64_t needed = nim->iname_offset + static_cast<int64_t>(total);
    V4D_RETURN_ERROR_IF(file_size < needed, ErrorCode::kTruncated,
                        where + ": the header declares " + std::to_string(steps) +
                            " volumes ending at byte " + std::to_string(needed) +
                            ", the file is " + std::to_string(file_size) + " bytes",
                        file_size, "vox_offset");
  }
  znzFile file = znzopen(nim->iname, "rb", compressed ? 1 : 0);
  V4D_RETURN_ERROR_IF(znz_isnull(file), ErrorCode::kIoError,
                      "cannot open the data of " + where + ": " + std::strerror(errno));
  if (znzseek(file, nim->iname_offset, SEEK_SET) < 0) {
    znzclose(file);
    return Status(ErrorCode::kTruncated, where + ": data offset is past the end", nim->iname_offset,
                  "vox_offset");
  }
  const int64_t offset = nim->iname_offset;
  return std::unique_ptr<VolumeSequence>(new NiftiSequence(
      std::move(nim), file, std::move(*info), steps, offset, file_size, options));
}

namespace {

Status fill_nifti_header(const VolumeInfo& info, nifti_image& nim) {
  nim.dx = nim.pixdim[1] = info.spacing[0];
  nim.dy = nim.pixdim[2] = info.spacing[1];
  nim.dz = nim.pixdim[3] = info.spacing[2];
  nim.dt = nim.pixdim[4] = info.time_step;
  nim.xyz_units = kNiftiSpatialUnits[static_cast<size_t>(info.spatial_unit)];
  nim.time_units = kNiftiTimeUnits[static_cast<size_t>(info.time_unit)];
  nim.toffset = info.time_offset;
  nim.scl_slope = info.scale_slope;
  nim.scl_inter = info.scale_intercept;

  const auto& md = info.metadata;
  for (const auto& f : kNumericFields) {
    V4D_ASSIGN_OR_RETURN(nim.*f.member, metadata_double(info, f.key, 0.0));
  }
  for (const auto& f : kIntFields) {
    V4D_ASSIGN_OR_RETURN(double v, metadata_double(info, f.key, -1.0));
    if (v != -1.0) nim.*f.member = static_cast<int>(v);
  }
  V4D_ASSIGN_OR_RETURN(double slice_start, metadata_double(info, "nifti.slice_start", 0.0));
  V4D_ASSIGN_OR_RETURN(double slice_end, metadata_double(info, "nifti.slice_end", 0.0));
  nim.slice_start = static_cast<int64_t>(slice_start);
  nim.slice_end = static_cast<int64_t>(slice_end);

  nifti_dmat44 affine;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) affine.m[r][c] = info.voxel_to_world[r][c];
  }
  if (!md.contains("nifti.qform_code")) {
    // No NIfTI origin: describe the affine both ways, as scanner coordinates.
    nim.qform_code = nim.sform_code = NIFTI_XFORM_SCANNER_ANAT;
    double dx, dy, dz;
    nifti_dmat44_to_quatern(affine, &nim.quatern_b, &nim.quatern_c, &nim.quatern_d,
                            &nim.qoffset_x, &nim.qoffset_y, &nim.qoffset_z, &dx, &dy, &dz,
                            &nim.qfac);
  }
  // qfac is pixdim[0] as stored, which NIfTI says must be -1 or 1: like nibabel, anything but a
  // negative number reads as 1 (libnifti would write 0 as 1 otherwise).
  nim.qto_xyz = nifti_quatern_to_dmat44(nim.quatern_b, nim.quatern_c, nim.quatern_d,
                                        nim.qoffset_x, nim.qoffset_y, nim.qoffset_z, nim.dx,
                                        nim.dy, nim.dz, nim.qfac < 0 ? -1.0 : 1.0);
  nim.sto_xyz = affine;
  if (nim.sform_code == 0) {
    auto it = md.find("nifti.srow");
    if (it != md.end()) {
      const char* p = it->second.c_str();
      for (int i = 0; i < 12; ++i) {
        char* end = nullptr;
        nim.sto_xyz.m[i / 4][i % 4] = std::strtod(p, &end);
        V4D_RETURN_ERROR_IF(end == p, ErrorCode::kInvalidArgument,
                            "metadata 'nifti.srow' must hold 12 numbers");
        p = end;
      }
    }
  }
  return write_extensions(info, nim);
}

// The header, extender and extensions of a single-file NIfTI, as bytes. libnifti converts the
// nifti_image to the on-disk header struct; v4d writes the bytes itself because libnifti 3.0.1's
// nifti_image_write_hdr_img2 writes a NIfTI-1 header (with a wrong data offset) when asked for a
// single-file NIfTI-2 whose dims would fit NIfTI-1.
Result<std::vector<uint8_t>> encode_header(const VolumeInfo& info, nifti_image& nim, int64_t ndim,
                                           int version) {
  // Unused dims read 1, as most writers store them.
  int64_t* named[8] = {nullptr, &nim.nx, &nim.ny, &nim.nz, &nim.nt, &nim.nu, &nim.nv, &nim.nw};
  for (int64_t i = ndim + 1; i < 8; ++i) nim.dim[i] = *named[i] = 1;
  nim.nifti_type = NIFTI_FTYPE_NIFTI1_1;  // one file (.nii): libnifti's code for both versions
  int64_t extensions_size = 0;
  for (int i = 0; i < nim.num_ext; ++i) extensions_size += nim.ext_list[i].esize;
  const int64_t header_size = version == 2 ? 540 : 348;
  nim.iname_offset = header_size + 4 + extensions_size;  // a multiple of 16: esize is one

  std::vector<uint8_t> bytes;
  if (version == 2) {
    nifti_2_header h;
    V4D_RETURN_ERROR_IF(nifti_convert_nim2n2hdr(&nim, &h) != 0, ErrorCode::kInternal,
                        "libnifti could not build a NIfTI-2 header");
    V4D_RETURN_IF_ERROR(restore_stored_fields(info, nim, h));
    h.vox_offset = nim.iname_offset;
    std::memcpy(h.magic, "n+2\0\r\n\032\n", 8);
    bytes.resize(sizeof(h));
    std::memcpy(bytes.data(), &h, sizeof(h));
  } else {
    nifti_1_header h;
    V4D_RETURN_ERROR_IF(nifti_convert_nim2n1hdr(&nim, &h) != 0, ErrorCode::kInvalidArgument,
                        "the header does not fit NIfTI-1");
    V4D_RETURN_IF_ERROR(restore_stored_fields(info, nim, h));
    h.vox_offset = static_cast<float>(nim.iname_offset);
    std::memcpy(h.magic, "n+1\0", 4);
    bytes.resize(sizeof(h));
    std::memcpy(bytes.data(), &h, sizeof(h));
  }
  V4D_RETURN_ERROR_IF(static_cast<int64_t>(bytes.size()) != header_size, ErrorCode::kInternal,
                      "unexpected NIfTI header struct size");
  // Extender: byte 0 says whether extensions follow; each is esize, ecode, esize − 8 bytes.
  bytes.push_back(nim.num_ext > 0 ? 1 : 0);
  bytes.insert(bytes.end(), 3, 0);
  for (int i = 0; i < nim.num_ext; ++i) {
    const nifti1_extension& ext = nim.ext_list[i];
    for (int32_t v : {ext.esize, ext.ecode}) {
      for (int b = 0; b < 4; ++b) bytes.push_back(static_cast<uint8_t>(static_cast<uint32_t>(v) >> (8 * b)));
    }
    bytes.insert(bytes.end(), ext.edata, ext.edata + (ext.esize - 8));
  }
  return bytes;
}

}  // namespace

Status write_nifti(VolumeSequence& sequence, const std::filesystem::path& path,
                   const NiftiWriteOptions& options) {
  quiet_libnifti();
  const std::string name = path.filename().string();
  V4D_RETURN_ERROR_IF(!is_stream_destination(path) &&
                          (name.size() <= 4 || (!name.ends_with(".nii") && !name.ends_with(".nii.gz"))),
                      ErrorCode::kInvalidArgument,
                      "NIfTI output must end in .nii or .nii.gz (or be a stream, - for standard output): '" +
                          path.string() + "'");
  const VolumeInfo& info = sequence.info();
  V4D_RETURN_IF_ERROR(info.validate());
  const uint32_t steps = sequence.step_count();
  V4D_RETURN_ERROR_IF(steps == 0, ErrorCode::kInvalidArgument, "cannot write an empty sequence");

  int version = options.version;
  if (version == 0) {
    V4D_ASSIGN_OR_RETURN(double v, metadata_double(info, "nifti.version", 1.0));
    version = v == 2.0 ? 2 : 1;
  }
  V4D_RETURN_ERROR_IF(version != 1 && version != 2, ErrorCode::kInvalidArgument,
                      "NIfTI version must be 1 or 2");
  const uint64_t largest = std::max<uint64_t>({info.dims.x, info.dims.y, info.dims.z, steps});
  if (largest > 32767) {
    V4D_RETURN_ERROR_IF(options.version == 1, ErrorCode::kInvalidArgument,
                        "NIfTI-1 dims are limited to 32767");
    version = 2;
  }

  // dim[0]: 4 for a series; otherwise what the source recorded, if it still fits the data.
  int64_t ndim = steps > 1 ? 4 : info.dims.z > 1 ? 3 : info.dims.y > 1 ? 2 : 1;
  V4D_ASSIGN_OR_RETURN(double recorded_ndim, metadata_double(info, "nifti.ndim", 3.0));
  if (recorded_ndim >= static_cast<double>(ndim) && recorded_ndim <= 4) {
    ndim = static_cast<int64_t>(recorded_ndim);
  }
  const int64_t dims[8] = {ndim, info.dims.x, info.dims.y, info.dims.z, steps, 1, 1, 1};
  NiftiImagePtr nim(nifti_make_new_nim(dims, nifti_datatype_of(info.type), 0));
  V4D_RETURN_ERROR_IF(!nim, ErrorCode::kInternal, "libnifti could not make a header");
  V4D_RETURN_IF_ERROR(fill_nifti_header(info, *nim));

  V4D_ASSIGN_OR_RETURN(std::vector<uint8_t> header, encode_header(info, *nim, ndim, version));

  V4D_ASSIGN_OR_RETURN(AtomicFile out, AtomicFile::create(path));
  // Plain .nii straight to the file, .nii.gz through GzipStream into it: either way every byte
  // goes through AtomicFile, whose errors name the output and the system's reason, and which
  // starts writing back to disk while later steps are still being produced.
  std::optional<GzipStream> gzip;
  if (name.ends_with(".gz")) gzip.emplace([&out](std::span<const uint8_t> b) { return out.write(b); });
  auto write = [&](std::span<const uint8_t> bytes) -> Status {
    return gzip ? gzip->write(bytes) : out.write(bytes);
  };
  Status status = write(header);
  Volume step;
  for (uint32_t t = 0; t < steps && status.ok(); ++t) {
    status = sequence.read_step(t, step);
    if (!status.ok()) break;
    if (step.dims() != info.dims || step.type() != info.type) {
      status = Status(ErrorCode::kInternal, "step " + std::to_string(t) + " has the wrong shape");
      break;
    }
    status = write(step.bytes());
  }
  V4D_RETURN_IF_ERROR(status);
  if (gzip) V4D_RETURN_IF_ERROR(gzip->finish());
  return out.commit();
}

}  // namespace v4d
