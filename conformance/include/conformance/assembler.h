// Spec-level writers of MVD and DLLO files, independent of the reference encoders: every field is
// given by the caller, nothing is chosen, clustered or checked. The conformance generator uses them
// for the vectors the encoders never write (raw tables and payloads, hand-placed octants) and for
// negative vectors: a valid file is assembled, then one field is changed — before assembly for
// structure (a table entry, an octant key), after it for bytes (a reserved field, a CRC), with
// `refresh_crc` making the damage reach the check it targets instead of the CRC in front of it.
#ifndef CONFORMANCE_ASSEMBLER_H_
#define CONFORMANCE_ASSEMBLER_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "v4d/volume.h"

namespace conformance {

// Where the assembler put each section, for byte patches.
struct SectionAt {
  uint64_t offset = 0, size = 0;
};
struct GovAt {
  SectionAt gov;                 // the GovHeader's first byte .. the last step record's end
  std::vector<SectionAt> steps;  // each step record, header included
};
struct FileLayout {
  uint64_t header_size = 0;
  uint64_t step_crc_at = 0;  // offset of the CRC in a step record: MVD 24, DLLO 20
  std::vector<GovAt> govs;
  SectionAt index, footer;
};

enum class Section : uint8_t { kFileHeader, kGovHeader, kStepRecord, kIndex, kFooter };
// Recomputes the CRC-32 of one section after its bytes were patched (`gov`, `step`: which one).
void refresh_crc(std::vector<uint8_t>& file, const FileLayout& layout, Section section, size_t gov = 0,
                 size_t step = 0);

// ---- MVD (spec/mvd.md) ----

struct MvdKeyBlock {
  uint8_t kind = 1;    // 1 homogeneous, 2 voxels
  uint8_t coding = 0;  // kind 2: block coding id
  v4d::Dims shape;
  uint32_t last_volume_number = 0;
  double value = 0;              // kind 1
  std::vector<uint8_t> payload;  // kind 2, already coded
};
struct MvdStep {
  uint8_t table_coding = 0;     // 0 raw, 1 deflate, 2 deflate-delta
  std::vector<uint32_t> table;  // one entry per block location
  std::vector<MvdKeyBlock> new_keyblocks;
  std::optional<std::vector<uint8_t>> coded_table;  // written as the table verbatim (bad streams)
};
struct MvdGov {
  std::vector<MvdStep> steps;
};
struct MvdFile {
  v4d::VolumeInfo info;
  uint16_t version_minor = 0;
  uint8_t error_mode = 0;
  double error_bound = 0;
  v4d::Dims block{8, 8, 8};
  uint32_t gov_length = 1;
  std::vector<MvdGov> govs;  // steps are numbered from 0 across GOVs
};
std::vector<uint8_t> assemble_mvd(const MvdFile& file, FileLayout* layout = nullptr);

// ---- DLLO (spec/dllo.md) ----

struct DlloOctant {
  uint32_t root = 0;
  uint64_t code = 1;    // the code key, leading one included
  uint8_t kind = 1;     // 0 pseudo-empty, 1 homogeneous, 2 voxels
  double value = 0;     // kind 1, in the voxel type
  float mean = 0, variance = 0;
  uint8_t coding = 0;            // kind 2
  std::vector<uint8_t> payload;  // kind 2, already coded
};
struct DlloStep {
  uint8_t kind = 0;  // 0 key frame, 1 delta, 2 dense
  std::vector<DlloOctant> octants;
  std::vector<uint8_t> dense;  // kind 2: the raw volume
  std::optional<std::vector<uint8_t>> raw_body;  // written as the body verbatim (bad records)
};
struct DlloGov {
  std::vector<DlloStep> steps;
};
struct DlloFile {
  v4d::VolumeInfo info;
  uint16_t version_minor = 0;
  uint8_t error_mode = 0;
  uint8_t root_level = 3, min_leaf_level = 0;
  uint32_t gov_length = 1;
  double background = 0, error_bound = 0, variance_threshold = 0;
  std::vector<DlloGov> govs;
};
std::vector<uint8_t> assemble_dllo(const DlloFile& file, FileLayout* layout = nullptr);

// The code key of the node at depth `d` with coordinates (x, y, z) in its root.
uint64_t octant_code(uint32_t depth, uint32_t x, uint32_t y, uint32_t z);

}  // namespace conformance

#endif  // CONFORMANCE_ASSEMBLER_H_
