#include "format.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "v4d/crc32.h"
#include "v4d/volume_info_block.h"

namespace dllo::format {

using v4d::ByteReader;
using v4d::ByteWriter;
using v4d::ErrorCode;
using v4d::Status;

std::vector<uint8_t> write_file_header(const FileHeader& h) {
  ByteWriter w;
  w.bytes(kFileMagic);
  w.u16(kVersionMajor);
  w.u16(minor_version_for(h.info.type));
  w.u32(0);  // header_size, patched below
  w.u32(h.info.dims.x);
  w.u32(h.info.dims.y);
  w.u32(h.info.dims.z);
  w.u32(h.step_count);
  w.u8(static_cast<uint8_t>(h.info.type));
  w.u8(static_cast<uint8_t>(h.error_mode));
  w.u8(h.root_level);
  w.u8(h.min_leaf_level);
  w.u32(h.gov_length);
  w.f64(h.background);
  w.f64(h.error_bound);
  w.f64(h.variance_threshold);
  v4d::write_volume_info_block(w, h.info);
  w.patch_u32(12, static_cast<uint32_t>(w.size() + 4));
  w.u32(v4d::crc32(w.data()));
  return w.take();
}

v4d::Result<uint32_t> parse_header_size(std::span<const uint8_t> fixed) {
  V4D_RETURN_ERROR_IF(fixed.size() < kHeaderFixedSize, ErrorCode::kTruncated, "file shorter than a DLLO header", 0,
                      "header");
  V4D_RETURN_ERROR_IF(std::memcmp(fixed.data(), kFileMagic.data(), kFileMagic.size()) != 0, ErrorCode::kCorrupt,
                      "not a DLLO file (bad magic)", 0, "magic");
  ByteReader r(fixed.first(16));
  r.skip(8, "magic");
  const uint16_t major = r.u16("version_major");
  (void)r.u16("version_minor");  // minor versions are backward compatible: any is read
  const uint32_t size = r.u32("header_size");
  V4D_RETURN_ERROR_IF(major != kVersionMajor, ErrorCode::kUnsupported,
                      "DLLO major version " + std::to_string(major) + " (this decoder reads 1)", 8, "version_major");
  V4D_RETURN_ERROR_IF(size < kHeaderFixedSize + 4 || size > kMaxHeaderSize, ErrorCode::kCorrupt,
                      "header_size " + std::to_string(size) + " out of range", 12, "header_size");
  return size;
}

v4d::Result<FileHeader> parse_file_header(std::span<const uint8_t> bytes) {
  const auto size = static_cast<int64_t>(bytes.size());
  V4D_RETURN_ERROR_IF(!v4d::trailing_crc32_ok(bytes), ErrorCode::kChecksumMismatch, "file header CRC-32 does not match", size - 4, "header_crc32");
  FileHeader h;
  ByteReader r(bytes.first(bytes.size() - 4));
  r.skip(16, "magic");
  h.info.dims.x = r.u32("dims_x");
  h.info.dims.y = r.u32("dims_y");
  h.info.dims.z = r.u32("dims_z");
  h.step_count = r.u32("step_count");
  const uint8_t type = r.u8("voxel_type");
  const uint8_t mode = r.u8("error_mode");
  h.root_level = r.u8("root_level");
  h.min_leaf_level = r.u8("min_leaf_level");
  h.gov_length = r.u32("gov_length");
  h.background = r.f64("background");
  h.error_bound = r.f64("error_bound");
  h.variance_threshold = r.f64("variance_threshold");
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(!v4d::is_valid_voxel_type(type), ErrorCode::kCorrupt, "unknown voxel type", 32, "voxel_type");
  h.info.type = static_cast<v4d::VoxelType>(type);
  V4D_RETURN_ERROR_IF(mode > 2, ErrorCode::kCorrupt, "unknown error mode", 33, "error_mode");
  h.error_mode = static_cast<ErrorMode>(mode);
  V4D_RETURN_ERROR_IF(h.root_level > 10 || h.min_leaf_level > h.root_level, ErrorCode::kCorrupt,
                      "levels out of range (min_leaf_level ≤ root_level ≤ 10)", 34, "root_level");
  V4D_RETURN_ERROR_IF(h.step_count < 1, ErrorCode::kCorrupt, "step_count must be ≥ 1", 28, "step_count");
  V4D_RETURN_ERROR_IF(h.gov_length < 1, ErrorCode::kCorrupt, "gov_length must be ≥ 1", 36, "gov_length");
  V4D_RETURN_ERROR_IF(!v4d::is_voxel_value(h.background, h.info.type), ErrorCode::kCorrupt,
                      "background must be a value of the voxel type", 40, "background");
  V4D_RETURN_ERROR_IF(!std::isfinite(h.error_bound) || h.error_bound < 0, ErrorCode::kCorrupt,
                      "error_bound must be finite and ≥ 0", 48, "error_bound");
  V4D_RETURN_ERROR_IF(std::isnan(h.variance_threshold) || h.variance_threshold < 0, ErrorCode::kCorrupt,
                      "variance_threshold must be ≥ 0 (or +inf)", 56, "variance_threshold");
  v4d::read_volume_info_block(r, h.info);
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(r.remaining() != 0, ErrorCode::kCorrupt, "metadata entries do not end at the header's CRC",
                      static_cast<int64_t>(r.offset()), "metadata_count");
  Status valid = h.info.validate();
  V4D_RETURN_ERROR_IF(!valid.ok(), ErrorCode::kCorrupt, "invalid geometry: " + valid.message(), 16, "dims");
  return h;
}

uint32_t step_record_crc(std::span<const uint8_t> header, std::span<const uint8_t> body) {
  return v4d::crc32(body, v4d::crc32(header.first(20)));
}

std::vector<uint8_t> write_step_record_header(const StepRecordHeader& s, std::span<const uint8_t> body) {
  ByteWriter w;
  w.u32(s.step);
  w.u8(static_cast<uint8_t>(s.kind));
  w.zeros(3);
  w.u32(s.record_count);
  w.u64(body.size());
  w.u32(step_record_crc(w.data(), body));
  return w.take();
}

v4d::Result<StepRecordHeader> parse_step_record_header(std::span<const uint8_t> bytes, uint64_t offset) {
  ByteReader r(bytes, offset);
  StepRecordHeader s;
  s.step = r.u32("step");
  const uint8_t kind = r.u8("step_kind");
  r.reserved_zero(r.u8("reserved"), "reserved");
  r.reserved_zero(r.u16("reserved"), "reserved");
  s.record_count = r.u32("record_count");
  s.body_size = r.u64("body_size");
  s.crc = r.u32("record_crc32");
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(kind > 2, ErrorCode::kCorrupt, "unknown step record kind", static_cast<int64_t>(offset + 4),
                      "step_kind");
  s.kind = static_cast<StepKind>(kind);
  V4D_RETURN_ERROR_IF(uint64_t{s.record_count} * kMinOctantRecordSize > s.body_size, ErrorCode::kCorrupt,
                      "record_count exceeds what the body can hold", static_cast<int64_t>(offset + 8), "record_count");
  return s;
}

namespace {

// Bits of x, y, z (d each) interleaved, z most significant within each triple.
uint64_t morton(const OctantKey& k) {
  uint64_t m = 0;
  for (int b = k.depth - 1; b >= 0; --b) {
    m = (m << 3) | ((uint64_t{k.z} >> b & 1) << 2) | ((uint64_t{k.y} >> b & 1) << 1) | (uint64_t{k.x} >> b & 1);
  }
  return m;
}

bool representable(double v, v4d::VoxelType type) {
  switch (type) {
    case v4d::VoxelType::kU8: return v == std::floor(v) && v >= 0 && v <= 255;
    case v4d::VoxelType::kU16: return v == std::floor(v) && v >= 0 && v <= 65535;
    case v4d::VoxelType::kI16: return v == std::floor(v) && v >= -32768 && v <= 32767;
    case v4d::VoxelType::kF32: return true;  // any bit pattern: lossless files keep NaN and Inf
    case v4d::VoxelType::kI32: return v == std::floor(v) && v >= -2147483648.0 && v <= 2147483647.0;
    case v4d::VoxelType::kU32: return v == std::floor(v) && v >= 0 && v <= 4294967295.0;
    case v4d::VoxelType::kF64: return true;  // any bit pattern, as f32
  }
  return false;
}

void write_value(ByteWriter& w, double v, v4d::VoxelType type) {
  switch (type) {
    case v4d::VoxelType::kU8: w.u8(static_cast<uint8_t>(v)); return;
    case v4d::VoxelType::kU16: w.u16(static_cast<uint16_t>(v)); return;
    case v4d::VoxelType::kI16: w.i16(static_cast<int16_t>(v)); return;
    case v4d::VoxelType::kF32: w.f32(static_cast<float>(v)); return;
    case v4d::VoxelType::kI32: w.u32(static_cast<uint32_t>(static_cast<int32_t>(v))); return;
    case v4d::VoxelType::kU32: w.u32(static_cast<uint32_t>(v)); return;
    case v4d::VoxelType::kF64: w.f64(v); return;
  }
}

double read_value(ByteReader& r, v4d::VoxelType type) {
  switch (type) {
    case v4d::VoxelType::kU8: return r.u8("value");
    case v4d::VoxelType::kU16: return r.u16("value");
    case v4d::VoxelType::kI16: return static_cast<int16_t>(r.u16("value"));
    case v4d::VoxelType::kF32: return r.f32("value");
    case v4d::VoxelType::kI32: return static_cast<int32_t>(r.u32("value"));
    case v4d::VoxelType::kU32: return r.u32("value");
    case v4d::VoxelType::kF64: return r.f64("value");
  }
  return 0;
}

}  // namespace

uint64_t octant_code(const OctantKey& k) { return (uint64_t{1} << (3 * k.depth)) | morton(k); }

void write_octant_record(ByteWriter& w, const OctantRecord& rec, uint32_t previous_root, v4d::VoxelType type) {
  w.varint(rec.key.root - previous_root);
  w.varint(octant_code(rec.key));
  w.u8(static_cast<uint8_t>(rec.kind));
  if (rec.kind == RecordKind::kPseudoEmpty) return;
  if (rec.kind == RecordKind::kHomogeneous) {
    write_value(w, rec.value, type);
    w.f32(rec.mean);
    w.f32(rec.variance);
    return;
  }
  w.u8(static_cast<uint8_t>(rec.coding));
  w.varint(rec.payload.size());
  w.bytes(rec.payload);
}

Status read_octant_record(ByteReader& r, const Forest& forest, v4d::VoxelType type, uint32_t& previous_root,
                          OctantRecord& out) {
  const uint64_t at = r.offset();
  const uint64_t root_delta = r.varint("root_delta");
  const uint64_t code = r.varint("octant_key");
  const uint8_t kind = r.u8("octant_kind");
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(root_delta >= forest.root_count() || previous_root + root_delta >= forest.root_count(),
                      ErrorCode::kCorrupt, "octant root outside the forest", static_cast<int64_t>(at), "root_delta");
  // The leading 1 gives the depth: code < 2^(3d + 1), code ≥ 2^(3d).
  int bits = 0;
  while (bits < 64 && (code >> bits) > 1) ++bits;
  V4D_RETURN_ERROR_IF(code == 0 || bits % 3 != 0 || bits / 3 > forest.max_depth(), ErrorCode::kCorrupt,
                      "octant key is not a key of this tree", static_cast<int64_t>(at), "octant_key");
  OctantKey k;
  k.root = previous_root + static_cast<uint32_t>(root_delta);
  k.depth = static_cast<uint8_t>(bits / 3);
  for (int b = k.depth - 1; b >= 0; --b) {
    const uint64_t digit = code >> (3 * b) & 7;
    k.x = k.x << 1 | static_cast<uint32_t>(digit & 1);
    k.y = k.y << 1 | static_cast<uint32_t>(digit >> 1 & 1);
    k.z = k.z << 1 | static_cast<uint32_t>(digit >> 2);
  }
  V4D_RETURN_ERROR_IF(!forest.contains(k), ErrorCode::kCorrupt, "octant outside the volume", static_cast<int64_t>(at),
                      "octant_key");
  V4D_RETURN_ERROR_IF(kind > 2, ErrorCode::kCorrupt, "unknown octant kind", static_cast<int64_t>(r.offset() - 1),
                      "octant_kind");
  previous_root = k.root;
  out = OctantRecord{};
  out.key = k;
  out.kind = static_cast<RecordKind>(kind);
  if (out.kind == RecordKind::kPseudoEmpty) return v4d::ok_status();
  if (out.kind == RecordKind::kHomogeneous) {
    const uint64_t value_at = r.offset();
    out.value = read_value(r, type);
    out.mean = r.f32("mean");
    out.variance = r.f32("variance");
    if (!r.ok()) return r.status();
    V4D_RETURN_ERROR_IF(!representable(out.value, type), ErrorCode::kCorrupt, "octant value is not a voxel value",
                        static_cast<int64_t>(value_at), "value");
    return v4d::ok_status();
  }
  const uint64_t coding_at = r.offset();
  const uint8_t coding = r.u8("coding");
  const uint64_t size = r.varint("payload_size");
  if (!r.ok()) return r.status();
  // An unknown coding id may come from a later minor version: unsupported, not corrupt.
  V4D_RETURN_ERROR_IF(!v4d::is_valid_block_coding(coding), ErrorCode::kUnsupported,
                      "unknown block coding " + std::to_string(coding) + " (from a later minor version?)",
                      static_cast<int64_t>(coding_at), "coding");
  V4D_RETURN_ERROR_IF(size > r.remaining(), ErrorCode::kTruncated, "payload runs past the step record",
                      static_cast<int64_t>(coding_at + 1), "payload_size");
  V4D_RETURN_ERROR_IF(k.depth != forest.max_depth(), ErrorCode::kCorrupt,
                      "a voxel octant above the minimum leaf size", static_cast<int64_t>(at), "octant_key");
  out.coding = static_cast<v4d::BlockCoding>(coding);
  out.payload_offset = r.offset();
  out.payload = r.bytes(static_cast<size_t>(size), "payload");
  if (!r.ok()) return r.status();
  const uint64_t need = forest.box(k).voxel_count() * v4d::voxel_size(type);
  V4D_RETURN_ERROR_IF(v4d::max_decoded_bytes(out.coding, size, type) < need, ErrorCode::kCorrupt,
                      "payload too small for the octant's voxels", static_cast<int64_t>(coding_at + 1),
                      "payload_size");
  return v4d::ok_status();
}

}  // namespace dllo::format
