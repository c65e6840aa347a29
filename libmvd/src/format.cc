#include "format.h"

#include <cmath>
#include <cstring>

#include "v4d/checked_math.h"
#include "v4d/crc32.h"
#include "v4d/volume_info_block.h"

namespace mvd {

namespace format {

using v4d::ByteReader;
using v4d::ByteWriter;
using v4d::ErrorCode;
using v4d::Status;

namespace {

// Appends the CRC-32 of everything written so far.
void seal(ByteWriter& w) { w.u32(v4d::crc32(w.data())); }

}  // namespace

std::vector<uint8_t> write_file_header(const FileHeader& h) {
  ByteWriter w;
  w.bytes(kFileMagic);
  w.u16(kVersionMajor);
  w.u16(h.version_minor);
  w.u32(0);  // header_size, patched below
  w.u32(h.info.dims.x);
  w.u32(h.info.dims.y);
  w.u32(h.info.dims.z);
  w.u32(h.step_count);
  w.u8(static_cast<uint8_t>(h.info.type));
  w.u8(static_cast<uint8_t>(h.error_mode));
  w.u16(static_cast<uint16_t>(h.block.x));
  w.u16(static_cast<uint16_t>(h.block.y));
  w.u16(static_cast<uint16_t>(h.block.z));
  w.u32(h.gov_length);
  w.u32(0);  // reserved
  w.f64(h.error_bound);
  v4d::write_volume_info_block(w, h.info);
  w.patch_u32(12, static_cast<uint32_t>(w.size() + 4));
  seal(w);
  return w.take();
}

v4d::Result<uint32_t> parse_header_size(std::span<const uint8_t> fixed) {
  ByteReader r(fixed);
  auto magic = r.bytes(8, "magic");
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(std::memcmp(magic.data(), kFileMagic.data(), 8) != 0, ErrorCode::kCorrupt,
                      "not an MVD file (bad magic)", 0, "magic");
  const uint16_t major = r.u16("version_major");
  (void)r.u16("version_minor");  // minor versions are backward compatible: any is read
  const uint32_t size = r.u32("header_size");
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(major != kVersionMajor, ErrorCode::kUnsupported,
                      "MVD major version " + std::to_string(major) + " (this decoder reads 1)", 8,
                      "version_major");
  V4D_RETURN_ERROR_IF(size < kHeaderFixedSize + 4 || size > kMaxHeaderSize, ErrorCode::kCorrupt,
                      "header_size " + std::to_string(size) + " out of range", 12, "header_size");
  return size;
}

v4d::Result<FileHeader> parse_file_header(std::span<const uint8_t> bytes) {
  V4D_ASSIGN_OR_RETURN(uint32_t size, parse_header_size(bytes));
  V4D_RETURN_ERROR_IF(bytes.size() < size, ErrorCode::kTruncated, "file header is cut short",
                      static_cast<int64_t>(bytes.size()), "header_size");
  bytes = bytes.first(size);
  V4D_RETURN_ERROR_IF(!v4d::trailing_crc32_ok(bytes), ErrorCode::kChecksumMismatch,
                      "file header CRC-32 does not match", size - 4, "header_crc32");
  FileHeader h;
  ByteReader r(bytes);
  r.skip(16, "magic");
  h.info.dims.x = r.u32("dims_x");
  h.info.dims.y = r.u32("dims_y");
  h.info.dims.z = r.u32("dims_z");
  h.step_count = r.u32("step_count");
  const uint8_t type = r.u8("voxel_type");
  const uint8_t mode = r.u8("error_mode");
  h.block.x = r.u16("block_x");
  h.block.y = r.u16("block_y");
  h.block.z = r.u16("block_z");
  h.gov_length = r.u32("gov_length");
  r.reserved_zero(r.u32("reserved0"), "reserved0");
  h.error_bound = r.f64("error_bound");
  v4d::read_volume_info_block(r, h.info);
  if (!r.ok()) return r.status();
  // Checked after the whole header is read, each at its own offset (spec/mvd.md §FileHeader).
  r.check_at(h.info.dims.x >= 1 && h.info.dims.y >= 1 && h.info.dims.z >= 1, ErrorCode::kCorrupt, 16, "dims",
             "every dim must be at least 1");
  r.check_at(h.step_count >= 1, ErrorCode::kCorrupt, 28, "step_count", "step_count must be at least 1");
  r.check_at(v4d::is_valid_voxel_type(type), ErrorCode::kCorrupt, 32, "voxel_type", "unknown voxel type");
  r.check_at(mode <= 2, ErrorCode::kCorrupt, 33, "error_mode", "unknown error mode");
  const uint16_t edges[3] = {static_cast<uint16_t>(h.block.x), static_cast<uint16_t>(h.block.y),
                             static_cast<uint16_t>(h.block.z)};
  const char* edge_fields[3] = {"block_x", "block_y", "block_z"};
  for (int a = 0; a < 3; ++a) {
    r.check_at(edges[a] >= 1 && edges[a] <= kMaxBlockEdge, ErrorCode::kCorrupt, 34 + 2 * a, edge_fields[a],
               "block edges must be 1..1024");
  }
  r.check_at(h.gov_length >= 1, ErrorCode::kCorrupt, 40, "gov_length", "gov_length must be at least 1");
  r.check_at(std::isfinite(h.error_bound) && h.error_bound >= 0 && (mode != 0 || h.error_bound == 0),
             ErrorCode::kCorrupt, 48, "error_bound", "error bound must be finite, ≥ 0, and 0 when lossless");
  if (!r.ok()) return r.status();
  h.info.type = static_cast<v4d::VoxelType>(type);
  h.error_mode = static_cast<ErrorMode>(mode);
  r.check(r.remaining() == 4, ErrorCode::kCorrupt, "header_size",
          "header_size does not match the header's contents");
  if (!r.ok()) return r.status();
  Status valid = h.info.validate();
  V4D_RETURN_ERROR_IF(!valid.ok(), ErrorCode::kCorrupt, "invalid geometry: " + valid.message(), 16, "dims");
  return h;
}

void write_step_record_header(ByteWriter& w, const StepRecordHeader& s) {
  w.u32(s.step);
  w.u32(s.new_keyblock_count);
  w.u8(static_cast<uint8_t>(s.table_coding));
  w.zeros(3);
  w.u32(s.table_size);
  w.u64(s.keyblocks_size);
  w.u32(s.crc);
}

v4d::Result<StepRecordHeader> parse_step_record_header(std::span<const uint8_t> bytes, uint64_t offset) {
  ByteReader r(bytes, offset);
  StepRecordHeader s;
  s.step = r.u32("step");
  s.new_keyblock_count = r.u32("new_keyblock_count");
  const uint8_t coding = r.u8("table_coding");
  for (int i = 0; i < 3; ++i) r.reserved_zero(r.u8("reserved"), "reserved");
  s.table_size = r.u32("table_size");
  s.keyblocks_size = r.u64("keyblocks_size");
  s.crc = r.u32("step_crc32");
  r.check(coding <= 2, ErrorCode::kCorrupt, "table_coding", "unknown table coding");
  if (!r.ok()) return r.status();
  s.table_coding = static_cast<TableCoding>(coding);
  return s;
}

void write_keyblock_record_header(ByteWriter& w, const KeyBlockRecordHeader& k) {
  w.u8(static_cast<uint8_t>(k.kind));
  w.u8(k.kind == KeyBlockKind::kVoxels ? static_cast<uint8_t>(k.coding) : 0);
  w.u16(0);
  w.u16(static_cast<uint16_t>(k.shape.x));
  w.u16(static_cast<uint16_t>(k.shape.y));
  w.u16(static_cast<uint16_t>(k.shape.z));
  w.u16(0);
  w.u32(k.last_volume_number);
  if (k.kind == KeyBlockKind::kHomogeneous) {
    w.f64(k.value);
  } else {
    w.u64(k.payload_size);
  }
}

KeyBlockRecordHeader read_keyblock_record_header(ByteReader& r, v4d::Dims block) {
  KeyBlockRecordHeader k;
  const uint8_t kind = r.u8("keyblock_kind");
  const uint8_t coding = r.u8("keyblock_coding");
  r.reserved_zero(r.u16("reserved"), "reserved");
  k.shape.x = r.u16("shape_x");
  k.shape.y = r.u16("shape_y");
  k.shape.z = r.u16("shape_z");
  r.reserved_zero(r.u16("reserved"), "reserved");
  k.last_volume_number = r.u32("last_volume_number");
  const uint64_t tail = r.u64("keyblock_value");
  if (!r.ok()) return k;
  r.check(kind == 1 || kind == 2, ErrorCode::kCorrupt, "keyblock_kind", "unknown KeyBlock kind");
  // An unknown coding id may come from a later minor version: unsupported, not corrupt.
  r.check(kind != 2 || v4d::is_valid_block_coding(coding), ErrorCode::kUnsupported, "keyblock_coding",
          "unknown block coding " + std::to_string(coding) + " (from a later minor version?)");
  r.check(kind != 1 || coding == 0, ErrorCode::kCorrupt, "keyblock_coding", "a homogeneous KeyBlock has coding 0");
  r.check(k.shape.x >= 1 && k.shape.y >= 1 && k.shape.z >= 1 && k.shape.x <= block.x &&
              k.shape.y <= block.y && k.shape.z <= block.z,
          ErrorCode::kCorrupt, "shape", "KeyBlock shape outside 1..block size");
  k.kind = static_cast<KeyBlockKind>(kind);
  k.coding = static_cast<v4d::BlockCoding>(coding);
  if (k.kind == KeyBlockKind::kHomogeneous) {
    std::memcpy(&k.value, &tail, 8);
  } else {
    k.payload_size = tail;
  }
  return k;
}

BlockGrid::BlockGrid(v4d::Dims volume_dims, v4d::Dims block_dims)
    : volume(volume_dims),
      block(block_dims),
      count{(volume_dims.x + block_dims.x - 1) / block_dims.x,
            (volume_dims.y + block_dims.y - 1) / block_dims.y,
            (volume_dims.z + block_dims.z - 1) / block_dims.z} {}

v4d::Dims BlockGrid::origin(uint64_t i) const {
  const uint32_t bx = static_cast<uint32_t>(i % count.x);
  const uint32_t by = static_cast<uint32_t>((i / count.x) % count.y);
  const uint32_t bz = static_cast<uint32_t>(i / (uint64_t{count.x} * count.y));
  return {bx * block.x, by * block.y, bz * block.z};
}

v4d::Dims BlockGrid::shape(uint64_t i) const {
  const v4d::Dims o = origin(i);
  return {std::min(block.x, volume.x - o.x), std::min(block.y, volume.y - o.y),
          std::min(block.z, volume.z - o.z)};
}

}  // namespace format
}  // namespace mvd
