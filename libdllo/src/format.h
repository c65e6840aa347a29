// DLLO file layout (spec/dllo.md): constants, and the writers and parsers of its own parts. The
// GOV container around them is the shared one (v4d/gov_container.h).
#ifndef V4D_LIBDLLO_SRC_FORMAT_H_
#define V4D_LIBDLLO_SRC_FORMAT_H_

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "dllo/forest.h"
#include "dllo/llo.h"
#include "dllo/reader.h"
#include "dllo/types.h"
#include "v4d/block_coding.h"
#include "v4d/byte_io.h"
#include "v4d/gov_container.h"
#include "v4d/status.h"
#include "v4d/volume.h"

namespace dllo::format {

inline constexpr std::array<uint8_t, 8> kFileMagic = {0x89, 'D', 'L', 'O', '\r', '\n', 0x1A, '\n'};
inline constexpr std::array<uint8_t, 8> kFooterMagic = {0x1A, 'D', 'L', 'O', 'I', 'D', 'X', '\n'};
inline constexpr uint32_t kGovMagic = 0x564F4744;    // "DGOV" little-endian
inline constexpr uint32_t kIndexMagic = 0x58444944;  // "DIDX"
inline const v4d::gov::Magics kMagics{kGovMagic, kIndexMagic, kFooterMagic};
inline constexpr uint16_t kVersionMajor = 1;
// Minor 1 added voxel types 5..7 (i32, u32, f64); a writer declares the lowest minor version
// that has its voxel type (minor_version_for), so files of the first types stay 1.0.
inline constexpr uint16_t kVersionMinor = 1;
inline uint16_t minor_version_for(v4d::VoxelType type) { return v4d::is_original_voxel_type(type) ? 0 : 1; }

inline constexpr size_t kHeaderFixedSize = 260;  // through metadata_count, before the entries
inline constexpr uint32_t kMaxHeaderSize = 16u << 20;
inline constexpr size_t kStepRecordHeaderSize = 24;
// The smallest octant record: root delta, key, kind (a pseudo-empty node).
inline constexpr size_t kMinOctantRecordSize = 3;

struct FileHeader {
  v4d::VolumeInfo info;
  uint32_t step_count = 0;
  ErrorMode error_mode = ErrorMode::kLossless;
  uint8_t root_level = 0;
  uint8_t min_leaf_level = 0;
  uint32_t gov_length = 1;
  double background = 0;
  double error_bound = 0;
  double variance_threshold = 0;  // ν; +inf when only the error bound decides
};
std::vector<uint8_t> write_file_header(const FileHeader& h);
// The header's size from its fixed part (at least kHeaderFixedSize bytes).
v4d::Result<uint32_t> parse_header_size(std::span<const uint8_t> fixed);
v4d::Result<FileHeader> parse_file_header(std::span<const uint8_t> bytes);

// StepKind (dllo/reader.h): a key frame replaces the decoder's tree by its octants; a delta
// (dLLO) changes it; a dense step replaces it by the whole volume, raw, as voxel octants of the
// minimum size (the encoder's choice when octant records would be larger: no step exceeds the
// raw size by more than its 24-byte header).

struct StepRecordHeader {
  uint32_t step = 0;
  StepKind kind = StepKind::kKeyFrame;
  uint32_t record_count = 0;  // octant records in the body
  uint64_t body_size = 0;
  uint32_t crc = 0;  // over header bytes 0..19, then the body
};
// Writes the header of a record whose body is `body` (computing the CRC).
std::vector<uint8_t> write_step_record_header(const StepRecordHeader& s, std::span<const uint8_t> body);
// Parses the 24 header bytes (the CRC is checked by the caller, who has the body).
v4d::Result<StepRecordHeader> parse_step_record_header(std::span<const uint8_t> bytes, uint64_t offset);
uint32_t step_record_crc(std::span<const uint8_t> header, std::span<const uint8_t> body);

// Octant records. The key of node (depth d; x, y, z at that depth) is the thesis's linear code
// with a leading 1: code = 2^(3d) | morton_d(x, y, z), written as an unsigned LEB128 varint; the
// root is written as the difference from the previous record's root.
enum class RecordKind : uint8_t { kPseudoEmpty = 0, kHomogeneous = 1, kVoxels = 2 };

struct OctantRecord {
  OctantKey key;
  RecordKind kind = RecordKind::kPseudoEmpty;
  double value = 0;                  // kHomogeneous: a voxel value of the file's type
  float mean = 0, variance = 0;      // kHomogeneous (a voxel octant's follow from its voxels)
  v4d::BlockCoding coding = v4d::BlockCoding::kRaw;  // kVoxels
  std::span<const uint8_t> payload;  // kVoxels: the box's voxels in `coding`
  uint64_t payload_offset = 0;       // file offset of payload[0] (parsing)
};

uint64_t octant_code(const OctantKey& k);
void write_octant_record(v4d::ByteWriter& w, const OctantRecord& r, uint32_t previous_root, v4d::VoxelType type);
// Reads one record; validates the key against the forest, the kind, the value against the type,
// the coding and the payload size (against what the box can need). `previous_root` is updated.
v4d::Status read_octant_record(v4d::ByteReader& r, const Forest& forest, v4d::VoxelType type, uint32_t& previous_root,
                               OctantRecord& out);

}  // namespace dllo::format

#endif  // V4D_LIBDLLO_SRC_FORMAT_H_
