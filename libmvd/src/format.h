// The on-disk structures of MVD v1 (spec/mvd.md), each declared once with its writer and its
// parser side by side, so that encoder and decoder cannot drift apart. Parsers validate every
// field against the spec's valid range and report the field name and absolute byte offset.
#ifndef V4D_LIBMVD_SRC_FORMAT_H_
#define V4D_LIBMVD_SRC_FORMAT_H_

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mvd/types.h"
#include "v4d/block_coding.h"
#include "v4d/byte_io.h"
#include "v4d/gov_container.h"
#include "v4d/status.h"
#include "v4d/volume.h"

namespace mvd::format {

inline constexpr std::array<uint8_t, 8> kFileMagic = {0x89, 'M', 'V', 'D', '\r', '\n', 0x1A, '\n'};
inline constexpr std::array<uint8_t, 8> kFooterMagic = {0x1A, 'M', 'V', 'D', 'I', 'D', 'X', '\n'};
inline constexpr uint32_t kGovMagic = 0x564F474D;    // "MGOV" little-endian
inline constexpr uint32_t kIndexMagic = 0x5844494D;  // "MIDX"
// The shared GOV container (v4d/gov_container.h) with MVD's magic numbers.
inline const v4d::gov::Magics kMagics{kGovMagic, kIndexMagic, kFooterMagic};
inline constexpr uint16_t kVersionMajor = 1;
// Minor 1 added block codings 3 and 4 (zstd), minor 2 coding 5 (prequantized), minor 3 voxel
// types 5..7 (i32, u32, f64); a writer declares the lowest minor version that has every coding
// and type it may use (minor_version_for).
inline constexpr uint16_t kVersionMinor = 3;
// 3 for the voxel types of 1.3, else 0 for deflate payloads (1.0 decoders read them), 2 for zstd
// with a lossy mode on integer voxels (the encoder then writes coding 5), else 1.
inline uint16_t minor_version_for(v4d::EntropyCoder coder, ErrorMode mode, v4d::VoxelType type) {
  if (!v4d::is_original_voxel_type(type)) return 3;
  if (coder == v4d::EntropyCoder::kDeflate) return 0;
  return mode != ErrorMode::kLossless && type != v4d::VoxelType::kF32 ? 2 : 1;
}

inline constexpr size_t kHeaderFixedSize = 252;
inline constexpr uint32_t kMaxHeaderSize = 16u << 20;
inline constexpr size_t kGovHeaderSize = v4d::gov::kGovHeaderSize;
inline constexpr size_t kStepRecordHeaderSize = 28;
inline constexpr size_t kKeyBlockRecordHeaderSize = 24;
inline constexpr uint32_t kEmptyBlock = 0xFFFFFFFF;
inline constexpr uint16_t kMaxBlockEdge = 1024;

enum class TableCoding : uint8_t { kRaw = 0, kDeflate = 1, kDeflateDelta = 2 };
enum class KeyBlockKind : uint8_t { kHomogeneous = 1, kVoxels = 2 };

struct FileHeader {
  v4d::VolumeInfo info;
  uint32_t step_count = 0;
  ErrorMode error_mode = ErrorMode::kLossless;
  double error_bound = 0;
  v4d::Dims block{16, 16, 16};
  uint32_t gov_length = 1;
  uint16_t version_minor = kVersionMinor;
};
std::vector<uint8_t> write_file_header(const FileHeader& h);
// Parses the fixed part (at least kHeaderFixedSize bytes) to learn header_size.
v4d::Result<uint32_t> parse_header_size(std::span<const uint8_t> fixed);
// Parses the whole header (header_size bytes from offset 0).
v4d::Result<FileHeader> parse_file_header(std::span<const uint8_t> bytes);

struct StepRecordHeader {
  uint32_t step = 0;
  uint32_t new_keyblock_count = 0;
  TableCoding table_coding = TableCoding::kRaw;
  uint32_t table_size = 0;
  uint64_t keyblocks_size = 0;
  uint32_t crc = 0;  // over header bytes 0..23, then the table and the KeyBlock records
};
void write_step_record_header(v4d::ByteWriter& w, const StepRecordHeader& s);
v4d::Result<StepRecordHeader> parse_step_record_header(std::span<const uint8_t> bytes, uint64_t offset);

struct KeyBlockRecordHeader {
  KeyBlockKind kind = KeyBlockKind::kVoxels;
  v4d::BlockCoding coding = v4d::BlockCoding::kRaw;
  v4d::Dims shape;
  uint32_t last_volume_number = 0;
  double value = 0;           // kHomogeneous
  uint64_t payload_size = 0;  // kVoxels
};
void write_keyblock_record_header(v4d::ByteWriter& w, const KeyBlockRecordHeader& k);
// Reads one record header from `r`, validating kind, coding, shape ≤ block and reserved fields.
KeyBlockRecordHeader read_keyblock_record_header(v4d::ByteReader& r, v4d::Dims block);

// Block-grid helpers shared by encoder and decoder.
struct BlockGrid {
  v4d::Dims volume, block, count;  // count = blocks per axis (ceil)
  explicit BlockGrid(v4d::Dims volume_dims, v4d::Dims block_dims);
  uint64_t block_count() const { return count.voxel_count(); }
  // Origin and shape (partial at the far edges) of block i, in block-grid order (x fastest).
  v4d::Dims origin(uint64_t i) const;
  v4d::Dims shape(uint64_t i) const;
};

}  // namespace mvd::format

#endif  // V4D_LIBMVD_SRC_FORMAT_H_
