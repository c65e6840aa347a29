// The negative vectors: base_mvd() and base_dllo() with one thing wrong each, and the error class
// a decoder must report when asked for the step named. Byte patches refresh the CRC of the section
// they touch (unless the CRC is the point), so that each vector reaches the check it targets.
#include <cstring>

#include "base_files.h"
#include "conformance/vectors.h"
#include "v4d/deflate.h"

namespace conformance {
namespace {

using v4d::ErrorCode;
constexpr uint32_t kE = 0xFFFFFFFF;

template <class T>
void put(std::vector<uint8_t>& f, uint64_t offset, T value) {
  std::memcpy(f.data() + offset, &value, sizeof(T));  // little-endian host, as the formats
}

struct Negatives {
  std::vector<NegativeVector> list;
  void add(std::string name, std::string format, std::string description, std::vector<uint8_t> bytes,
           uint32_t step, ErrorCode expect, std::string field = {}, bool strict = false) {
    NegativeVector v;
    v.name = std::move(name);
    v.format = std::move(format);
    v.description = std::move(description);
    v.bytes = std::move(bytes);
    v.step = step;
    v.expect = expect;
    v.field = std::move(field);
    v.strict = strict;
    list.push_back(std::move(v));
  }
};

// The assembled base with `change` applied to its structure.
template <class Change>
std::vector<uint8_t> mvd_with(Change change) {
  MvdFile f = base_mvd();
  change(f);
  return assemble_mvd(f);
}
template <class Change>
std::vector<uint8_t> dllo_with(Change change) {
  DlloFile f = base_dllo();
  change(f);
  return assemble_dllo(f);
}

// Byte patches shared by both formats' containers and headers.
void container_negatives(Negatives& n, const std::string& format, const std::vector<uint8_t>& base,
                         const FileLayout& layout, uint32_t gov1_first_step) {
  const std::string p = format + "-";
  {
    auto f = base;
    f[1] ^= 0x20;
    n.add(p + "bad-magic", format, "the file magic's second byte changed", f, 0, ErrorCode::kCorrupt, "magic");
  }
  {
    auto f = base;
    put<uint16_t>(f, 8, 2);
    refresh_crc(f, layout, Section::kFileHeader);
    n.add(p + "unknown-major-version", format, "version_major 2 (CRC valid)", f, 0, ErrorCode::kUnsupported,
          "version_major");
  }
  {
    auto f = base;
    f[16] ^= 1;
    n.add(p + "header-crc", format, "dims_x changed without its CRC", f, 0, ErrorCode::kChecksumMismatch,
          "header_crc32");
  }
  {
    auto f = base;
    for (uint64_t o : {16, 20, 24}) put<uint32_t>(f, o, 0x7FFFFFFF);
    refresh_crc(f, layout, Section::kFileHeader);
    n.add(p + "dims-overflow", format, "dims 2^31−1 on every axis: the byte size does not fit 62 bits", f, 0,
          ErrorCode::kCorrupt, "dims");
  }
  {
    auto f = base;
    put<uint32_t>(f, 12, 16u << 20);
    n.add(p + "header-size-beyond-file", format, "header_size 16 MiB in a file of a few KB (allocation bomb)", f,
          0, ErrorCode::kTruncated);
  }
  {
    auto f = base;
    put<uint32_t>(f, 28, 0);
    refresh_crc(f, layout, Section::kFileHeader);
    n.add(p + "zero-steps", format, "step_count 0", f, 0, ErrorCode::kCorrupt, "step_count");
  }
  {
    auto f = base;
    f[32] = 9;
    refresh_crc(f, layout, Section::kFileHeader);
    n.add(p + "unknown-voxel-type", format, "voxel_type 9", f, 0, ErrorCode::kCorrupt, "voxel_type");
  }
  {
    auto f = base;
    const uint64_t spacing = format == "mvd" ? 56 : 64;
    put<double>(f, spacing, 0.0);
    refresh_crc(f, layout, Section::kFileHeader);
    n.add(p + "zero-spacing", format, "spacing_x 0", f, 0, ErrorCode::kCorrupt, "spacing");
  }
  {
    auto f = base;
    f[(format == "mvd" ? 82 : 90) + 3] = 1;
    refresh_crc(f, layout, Section::kFileHeader);
    n.add(p + "reserved-in-header", format, "a byte of reserved1 set (CRC valid)", f, 0, ErrorCode::kCorrupt,
          "reserved1");
  }
  {
    auto f = base;
    f[layout.govs[0].gov.offset + 30] = 1;
    n.add(p + "gov-header-crc", format, "a GovHeader byte changed without its CRC", f, 0,
          ErrorCode::kChecksumMismatch, "gov_header_crc32");
  }
  {
    auto f = base;
    f[layout.govs[0].gov.offset + 30] = 1;
    refresh_crc(f, layout, Section::kGovHeader, 0);
    n.add(p + "reserved-in-gov-header", format, "a reserved GovHeader byte set (CRC valid)", f, 0,
          ErrorCode::kCorrupt, "reserved");
  }
  {
    auto f = base;
    put<uint64_t>(f, layout.govs[1].gov.offset + 16, uint64_t{1} << 40);
    refresh_crc(f, layout, Section::kGovHeader, 1);
    n.add(p + "gov-size-beyond-file", format, "GOV 1's gov_size 2^40 (allocation bomb; CRC valid)", f,
          gov1_first_step, ErrorCode::kCorrupt, "gov_header");
  }
  {
    auto f = base;
    const SectionAt& s = layout.govs[0].steps[0];
    f[s.offset + s.size - 1] ^= 0x55;
    n.add(p + "step-crc", format, "the last byte of step 0's record changed", f, 0, ErrorCode::kChecksumMismatch);
  }
  {
    auto f = base;
    f[layout.index.offset + 8 + 16 + 9] ^= 1;
    n.add(p + "index-crc", format, "a GovIndex entry changed without its CRC (strict reader)", f, 0,
          ErrorCode::kChecksumMismatch, "index_crc32", true);
  }
  {
    auto f = base;
    f[layout.footer.offset] ^= 1;
    n.add(p + "footer-crc", format, "index_offset changed without the footer's CRC (strict reader)", f, 0,
          ErrorCode::kChecksumMismatch, "footer_crc32", true);
  }
  {
    auto f = base;
    f[layout.footer.offset + 23] ^= 0x40;
    n.add(p + "footer-magic", format, "the footer magic's last byte changed (strict reader)", f, 0,
          ErrorCode::kCorrupt, "footer_magic", true);
  }
  {
    auto f = base;
    put<uint64_t>(f, layout.index.offset + 8 + 16, uint64_t{1} << 40);
    refresh_crc(f, layout, Section::kIndex);
    n.add(p + "index-offset-beyond-file", format, "GOV 1's index offset 2^40 (strict reader)", f, 0,
          ErrorCode::kCorrupt, "gov_size", true);
  }
  {
    auto f = base;
    put<uint64_t>(f, layout.index.offset + 8 + 16, layout.govs[0].gov.offset + 48);
    refresh_crc(f, layout, Section::kIndex);
    n.add(p + "index-offsets-overlap", format, "GOV 1's index offset inside GOV 0 (strict reader)", f, 0,
          ErrorCode::kCorrupt, "gov_header", true);
  }
  {
    auto f = base;
    put<uint32_t>(f, layout.index.offset + 8 + 16 + 8, layout.govs.size() + 5);
    refresh_crc(f, layout, Section::kIndex);
    n.add(p + "index-steps-not-contiguous", format, "GOV 1's first_step in the index leaves a gap (strict reader)",
          f, 0, ErrorCode::kCorrupt, "first_step", true);
  }
  {
    std::vector<uint8_t> f(base.begin(), base.begin() + static_cast<long>(layout.header_size - 10));
    n.add(p + "truncated-in-header", format, "cut 10 bytes before the header's end", f, 0, ErrorCode::kTruncated);
  }
  {
    std::vector<uint8_t> f(base.begin(), base.begin() + static_cast<long>(layout.header_size));
    n.add(p + "truncated-after-header", format, "cut at the end of the header: no GOV left", f, 0,
          ErrorCode::kNotFound);
  }
  {
    const SectionAt& s = layout.govs[1].steps[1];
    std::vector<uint8_t> f(base.begin(), base.begin() + static_cast<long>(s.offset + s.size / 2));
    n.add(p + "truncated-in-gov", format, "cut inside GOV 1's second step record: GOV 0 decodes, GOV 1 is missing",
          f, gov1_first_step, ErrorCode::kNotFound);
  }
  {
    std::vector<uint8_t> f(base.begin(), base.begin() + static_cast<long>(layout.footer.offset));
    n.add(p + "truncated-before-footer", format, "cut at the footer (strict reader)", f, 0, ErrorCode::kCorrupt,
          "footer_magic", true);
  }
}

void mvd_negatives(Negatives& n) {
  FileLayout layout;
  const std::vector<uint8_t> base = assemble_mvd(base_mvd(), &layout);
  container_negatives(n, "mvd", base, layout, 2);
  const SectionAt step0 = layout.govs[0].steps[0];
  const uint64_t table0 = step0.offset + 28, keyblocks0 = table0 + 4 * kBaseMvdLocations;
  {
    auto f = base;
    put<uint16_t>(f, 34, 0);
    refresh_crc(f, layout, Section::kFileHeader);
    n.add("mvd-zero-block", "mvd", "block_x 0", f, 0, ErrorCode::kCorrupt, "block_x");
  }
  {
    auto f = base;
    put<uint32_t>(f, 44, 1);
    refresh_crc(f, layout, Section::kFileHeader);
    n.add("mvd-reserved0", "mvd", "reserved0 set (CRC valid)", f, 0, ErrorCode::kCorrupt, "reserved0");
  }
  {
    auto f = base;
    f[step0.offset + 9] = 1;
    refresh_crc(f, layout, Section::kStepRecord, 0, 0);
    n.add("mvd-reserved-in-step", "mvd", "a reserved byte of step 0's record set (CRC valid)", f, 0,
          ErrorCode::kCorrupt, "reserved");
  }
  {
    auto f = base;
    put<uint64_t>(f, step0.offset + 16, uint64_t{1} << 50);
    refresh_crc(f, layout, Section::kStepRecord, 0, 0);
    n.add("mvd-keyblocks-size-beyond-gov", "mvd", "keyblocks_size 2^50 (allocation bomb; CRC valid)", f, 0,
          ErrorCode::kCorrupt, "keyblocks_size");
  }
  {
    auto f = base;
    put<uint64_t>(f, keyblocks0 + 24 + 16, uint64_t{1} << 40);
    refresh_crc(f, layout, Section::kStepRecord, 0, 0);
    n.add("mvd-payload-size-beyond-record", "mvd", "a KeyBlock's payload_size 2^40 (allocation bomb; CRC valid)", f,
          0, ErrorCode::kCorrupt, "payload_size");
  }
  {
    auto f = base;
    f[keyblocks0 + 2] = 1;
    refresh_crc(f, layout, Section::kStepRecord, 0, 0);
    n.add("mvd-reserved-in-keyblock", "mvd", "a KeyBlock's reserved byte set (CRC valid)", f, 0, ErrorCode::kCorrupt,
          "reserved");
  }
  using F = MvdFile;
  auto step = [](F& f, int g, int t) -> MvdStep& { return f.govs[g].steps[t]; };
  n.add("mvd-keyblock-index-out-of-range", "mvd", "step 1 names KeyBlock 7 of a GOV that has 4",
        mvd_with([&](F& f) { step(f, 0, 1).table[2] = 7; }), 1, ErrorCode::kCorrupt, "table");
  n.add("mvd-released-keyblock", "mvd", "step 1 names KeyBlock 0, released after step 0 (its LVN)",
        mvd_with([&](F& f) { step(f, 0, 1).table[2] = 0; }), 1, ErrorCode::kCorrupt, "table");
  n.add("mvd-lvn-before-first-use", "mvd", "a KeyBlock first used at step 1 with LVN 0",
        mvd_with([&](F& f) { step(f, 0, 1).new_keyblocks[0].last_volume_number = 0; }), 1, ErrorCode::kCorrupt,
        "last_volume_number");
  n.add("mvd-lvn-beyond-gov", "mvd", "a KeyBlock of GOV 0 (steps 0..1) with LVN 4",
        mvd_with([&](F& f) { step(f, 0, 0).new_keyblocks[1].last_volume_number = 4; }), 0, ErrorCode::kCorrupt,
        "last_volume_number");
  n.add("mvd-first-use-order", "mvd", "new KeyBlocks 0 and 1 first used in the wrong order",
        mvd_with([&](F& f) { std::swap(step(f, 0, 0).table[0], step(f, 0, 0).table[1]); }), 0,
        ErrorCode::kCorrupt, "table");
  n.add("mvd-unused-new-keyblock", "mvd", "step 1 defines KeyBlock 3 but no location uses it",
        mvd_with([&](F& f) { step(f, 0, 1).table[5] = kE; }), 1, ErrorCode::kCorrupt, "new_keyblock_count");
  n.add("mvd-keyblock-shape-mismatch", "mvd", "a 4×4×2 edge location given an 8×8×4 KeyBlock",
        mvd_with([&](F& f) { step(f, 0, 0).new_keyblocks[2].shape = {8, 8, 4}; }), 0, ErrorCode::kCorrupt,
        "table");
  n.add("mvd-homogeneous-out-of-range", "mvd", "a homogeneous u8 KeyBlock of value 300",
        mvd_with([&](F& f) { step(f, 0, 0).new_keyblocks[0].value = 300; }), 0, ErrorCode::kCorrupt, "value");
  n.add("mvd-homogeneous-not-integer", "mvd", "a homogeneous u8 KeyBlock of value 9.5",
        mvd_with([&](F& f) { step(f, 0, 1).new_keyblocks[0].value = 9.5; }), 1, ErrorCode::kCorrupt, "value");
  n.add("mvd-unknown-block-coding", "mvd", "a KeyBlock in block coding 9",
        mvd_with([&](F& f) { step(f, 0, 0).new_keyblocks[1].coding = 9; }), 0, ErrorCode::kUnsupported, "coding");
  n.add("mvd-raw-payload-short", "mvd", "a raw KeyBlock payload one byte short of its shape",
        mvd_with([&](F& f) { step(f, 0, 0).new_keyblocks[1].payload.pop_back(); }), 0, ErrorCode::kCorrupt,
        "payload");
  n.add("mvd-delta-table-on-first-step", "mvd", "deflate-delta table coding on the first step of GOV 1",
        mvd_with([&](F& f) { step(f, 1, 0).table_coding = 2; }), 2, ErrorCode::kCorrupt, "table_coding");
  n.add("mvd-unknown-table-coding", "mvd", "table coding 3",
        mvd_with([&](F& f) { step(f, 1, 1).table_coding = 3; }), 3, ErrorCode::kCorrupt, "table_coding");
  n.add("mvd-inflated-table-size-mismatch", "mvd", "a deflate table that inflates to 44 bytes instead of 48",
        mvd_with([&](F& f) {
          auto z = v4d::deflate_compress(std::vector<uint8_t>(44, 0xFF), 6);
          step(f, 1, 0).coded_table = *z;
        }),
        2, ErrorCode::kCorrupt);
  n.add("mvd-raw-table-size-mismatch", "mvd", "a raw table of 44 bytes instead of 48",
        mvd_with([&](F& f) { step(f, 1, 1).coded_table = std::vector<uint8_t>(44, 0xFF); }), 3,
        ErrorCode::kCorrupt, "table_size");
}

void dllo_negatives(Negatives& n) {
  FileLayout layout;
  const std::vector<uint8_t> base = assemble_dllo(base_dllo(), &layout);
  container_negatives(n, "dllo", base, layout, 3);
  const SectionAt step0 = layout.govs[0].steps[0];
  {
    auto f = base;
    f[34] = 11;
    refresh_crc(f, layout, Section::kFileHeader);
    n.add("dllo-root-level-above-10", "dllo", "root_level 11", f, 0, ErrorCode::kCorrupt, "root_level");
  }
  {
    auto f = base;
    f[35] = 4;
    refresh_crc(f, layout, Section::kFileHeader);
    n.add("dllo-min-leaf-above-root", "dllo", "min_leaf_level 4 above root_level 3", f, 0, ErrorCode::kCorrupt,
          "root_level");
  }
  {
    auto f = base;
    put<double>(f, 40, 7.5);
    refresh_crc(f, layout, Section::kFileHeader);
    n.add("dllo-background-not-a-value", "dllo", "background 7.5 for u8 voxels", f, 0, ErrorCode::kCorrupt,
          "background");
  }
  {
    auto f = base;
    f[step0.offset + 5] = 1;
    refresh_crc(f, layout, Section::kStepRecord, 0, 0);
    n.add("dllo-reserved-in-step", "dllo", "a reserved byte of step 0's record set (CRC valid)", f, 0,
          ErrorCode::kCorrupt, "reserved");
  }
  {
    auto f = base;
    f[step0.offset + 4] = 3;
    refresh_crc(f, layout, Section::kStepRecord, 0, 0);
    n.add("dllo-unknown-step-kind", "dllo", "step_kind 3", f, 0, ErrorCode::kCorrupt, "step_kind");
  }
  {
    auto f = base;
    put<uint64_t>(f, step0.offset + 12, uint64_t{1} << 50);
    refresh_crc(f, layout, Section::kStepRecord, 0, 0);
    n.add("dllo-body-size-beyond-gov", "dllo", "body_size 2^50 (allocation bomb; CRC valid)", f, 0,
          ErrorCode::kCorrupt, "body_size");
  }
  {
    auto f = base;
    put<uint32_t>(f, step0.offset + 8, 0x7FFFFFFF);
    refresh_crc(f, layout, Section::kStepRecord, 0, 0);
    n.add("dllo-record-count-beyond-body", "dllo", "record_count 2^31−1 in a body of a few bytes (CRC valid)", f, 0,
          ErrorCode::kCorrupt, "record_count");
  }
  using F = DlloFile;
  auto key = [](F& f) -> std::vector<DlloOctant>& { return f.govs[0].steps[0].octants; };
  auto octant = [](uint32_t root, uint64_t code, uint8_t kind, double value) {
    DlloOctant o;
    o.root = root;
    o.code = code;
    o.kind = kind;
    o.value = value;
    if (kind == 2) o.payload = {static_cast<uint8_t>(value)};
    return o;
  };
  n.add("dllo-key-zero", "dllo", "an octant key 0", dllo_with([&](F& f) { key(f)[1].code = 0; }), 0,
        ErrorCode::kCorrupt, "octant_key");
  n.add("dllo-key-bad-length", "dllo", "an octant key whose highest bit is not at a multiple of 3 (0b10)",
        dllo_with([&](F& f) { key(f)[1].code = 2; }), 0, ErrorCode::kCorrupt, "octant_key");
  n.add("dllo-key-too-deep", "dllo", "an octant of depth 4 in a tree of depths 0..3",
        dllo_with([&](F& f) { key(f)[2].code = octant_code(4, 5, 5, 5); }), 0, ErrorCode::kCorrupt, "octant_key");
  n.add("dllo-key-outside-volume", "dllo", "an octant of the clipped root 2 that lies beyond x = 20",
        dllo_with([&](F& f) { key(f)[5].code = octant_code(1, 1, 0, 0); }), 0, ErrorCode::kCorrupt, "octant_key");
  n.add("dllo-root-out-of-range", "dllo", "an octant of root 6 in a forest of 6 roots",
        dllo_with([&](F& f) { key(f).push_back(octant(6, 1, 1, 3)); }), 0, ErrorCode::kCorrupt, "root_delta");
  n.add("dllo-child-of-leaf", "dllo", "a key frame with a leaf and, after it, one of its children",
        dllo_with([&](F& f) { key(f).insert(key(f).begin() + 1, octant(0, octant_code(1, 1, 0, 0), 1, 3)); }), 0,
        ErrorCode::kCorrupt, "octant_key");
  n.add("dllo-duplicate-octant", "dllo", "a key frame with the same node twice",
        dllo_with([&](F& f) { key(f).insert(key(f).begin() + 2, key(f)[1]); }), 0, ErrorCode::kCorrupt,
        "octant_key");
  n.add("dllo-pseudo-empty-in-key-frame", "dllo", "a pseudo-empty node in a key frame",
        dllo_with([&](F& f) { key(f).insert(key(f).begin() + 6, octant(3, 1, 0, 0)); }), 0, ErrorCode::kCorrupt,
        "octant_kind");
  n.add("dllo-pseudo-empty-over-nothing", "dllo", "a delta's pseudo-empty node over the empty root 3",
        dllo_with([&](F& f) {
          auto& delta = f.govs[0].steps[1].octants;
          delta.insert(delta.begin() + 1, octant(3, 1, 0, 0));
        }),
        1, ErrorCode::kCorrupt, "octant_key");
  n.add("dllo-voxels-above-deepest-level", "dllo", "a voxel octant at depth 2 of a tree of depths 0..3",
        dllo_with([&](F& f) { key(f)[2].kind = 2, key(f)[2].payload.assign(8, 1); }), 0, ErrorCode::kCorrupt,
        "octant_key");
  n.add("dllo-unknown-octant-kind", "dllo", "octant_kind 3", dllo_with([&](F& f) { key(f)[1].kind = 3; }), 0,
        ErrorCode::kCorrupt, "octant_kind");
  n.add("dllo-unknown-block-coding", "dllo", "a voxel octant in block coding 9",
        dllo_with([&](F& f) { key(f)[3].coding = 9; }), 0, ErrorCode::kUnsupported, "coding");
  n.add("dllo-raw-payload-long", "dllo", "a raw one-voxel payload of two bytes",
        dllo_with([&](F& f) { key(f)[3].payload.push_back(0); }), 0, ErrorCode::kCorrupt, "payload");
  n.add("dllo-delta-before-key-frame", "dllo", "GOV 1 starts with a delta",
        dllo_with([&](F& f) {
          f.govs[1].steps[0].kind = 1;
          f.govs[1].steps[0].dense.clear();
          f.govs[1].steps[0].octants = {octant(0, 1, 1, 3)};
        }),
        3, ErrorCode::kCorrupt, "step_kind");
  n.add("dllo-dense-wrong-size", "dllo", "a dense step one byte short of the volume",
        dllo_with([&](F& f) { f.govs[1].steps[0].dense.pop_back(); }), 3, ErrorCode::kCorrupt, "body_size");
  n.add("dllo-varint-too-long", "dllo", "a root_delta varint of 11 bytes",
        dllo_with([&](F& f) {
          DlloStep& s = f.govs[0].steps[2];
          s.octants = {octant(0, 1, 1, 3)};
          // Ten continuation bytes and a last one: 11 bytes, then the rest of a homogeneous record.
          s.raw_body = std::vector<uint8_t>{0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x00,
                                            0x01, 0x01, 3,    0,    0,    0,    0,    0,    0,    0,    0};
        }),
        2, ErrorCode::kCorrupt, "root_delta");
  n.add("dllo-body-longer-than-records", "dllo", "a delta body with one byte after its last record",
        dllo_with([&](F& f) {
          DlloStep& s = f.govs[0].steps[1];
          s.octants = {s.octants[0]};
          s.raw_body = std::vector<uint8_t>{0x00, static_cast<uint8_t>(octant_code(1, 1, 1, 0)), 0x00, 0x00};
        }),
        1, ErrorCode::kCorrupt, "record_count");
}

}  // namespace

std::vector<NegativeVector> negative_vectors() {
  Negatives n;
  mvd_negatives(n);
  dllo_negatives(n);
  return std::move(n.list);
}

}  // namespace conformance
