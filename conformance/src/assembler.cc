#include "conformance/assembler.h"

#include <stdexcept>

#include "v4d/byte_io.h"
#include "v4d/crc32.h"
#include "v4d/deflate.h"
#include "v4d/gov_container.h"
#include "v4d/volume_info_block.h"

namespace conformance {
namespace {

constexpr uint8_t kMvdMagic[8] = {0x89, 'M', 'V', 'D', '\r', '\n', 0x1A, '\n'};
constexpr uint8_t kDlloMagic[8] = {0x89, 'D', 'L', 'O', '\r', '\n', 0x1A, '\n'};
const v4d::gov::Magics kMvdContainer{0x564F474D, 0x5844494D, {0x1A, 'M', 'V', 'D', 'I', 'D', 'X', '\n'}};
const v4d::gov::Magics kDlloContainer{0x564F4744, 0x58444944, {0x1A, 'D', 'L', 'O', 'I', 'D', 'X', '\n'}};

// CRC-32 of [begin, crc_at) continued over [crc_at + 4, end), stored at crc_at.
void write_crc(std::vector<uint8_t>& f, uint64_t begin, uint64_t crc_at, uint64_t end) {
  std::span<const uint8_t> all(f);
  uint32_t crc = v4d::crc32(all.subspan(begin, crc_at - begin));
  crc = v4d::crc32(all.subspan(crc_at + 4, end - crc_at - 4), crc);
  for (int i = 0; i < 4; ++i) f[crc_at + i] = static_cast<uint8_t>(crc >> (8 * i));
}

// The file header's first 16 bytes: magic, version, header_size (patched by finish_header).
void start_header(v4d::ByteWriter& w, const uint8_t (&magic)[8], uint16_t minor, const v4d::Dims& dims) {
  w.bytes(magic);
  w.u16(1);
  w.u16(minor);
  w.u32(0);
  w.u32(dims.x);
  w.u32(dims.y);
  w.u32(dims.z);
}

// The volume info block, then the header's size and (zero) CRC.
void finish_header(v4d::ByteWriter& w, const v4d::VolumeInfo& info) {
  v4d::write_volume_info_block(w, info);
  w.u32(0);  // header_crc32, by refresh_crc
  w.patch_u32(12, static_cast<uint32_t>(w.size()));
}

void put_value(v4d::ByteWriter& w, v4d::VoxelType type, double value) {
  switch (type) {
    case v4d::VoxelType::kU8: w.u8(static_cast<uint8_t>(value)); break;
    case v4d::VoxelType::kU16: w.u16(static_cast<uint16_t>(value)); break;
    case v4d::VoxelType::kI16: w.i16(static_cast<int16_t>(value)); break;
    case v4d::VoxelType::kF32: w.f32(static_cast<float>(value)); break;
    case v4d::VoxelType::kI32: w.u32(static_cast<uint32_t>(static_cast<int32_t>(value))); break;
    case v4d::VoxelType::kU32: w.u32(static_cast<uint32_t>(value)); break;
    case v4d::VoxelType::kF64: w.f64(value); break;
  }
}

std::vector<uint8_t> deflated(std::span<const uint8_t> bytes) {
  auto z = v4d::deflate_compress(bytes, 6);
  if (!z.ok()) throw std::runtime_error("deflate failed");
  return *z;
}

// After the file header in `w`: every GOV (its header, then `write_step(w, gov, step_number)` for
// each of its steps), the index and the footer; then every CRC.
template <class Gov, class ItemCount, class WriteStep>
std::vector<uint8_t> assemble_container(v4d::ByteWriter& w, const std::vector<Gov>& govs,
                                        const v4d::gov::Magics& magics, uint64_t step_crc_at, ItemCount item_count,
                                        WriteStep write_step, FileLayout* layout_out) {
  FileLayout layout;
  layout.header_size = w.size();
  layout.step_crc_at = step_crc_at;
  std::vector<v4d::gov::IndexEntry> index;
  uint32_t step = 0;
  for (size_t g = 0; g < govs.size(); ++g) {
    GovAt at;
    at.gov.offset = w.size();
    v4d::gov::GovHeader header;
    header.gov_index = static_cast<uint32_t>(g);
    header.first_step = step;
    header.step_count = static_cast<uint32_t>(govs[g].steps.size());
    header.item_count = item_count(govs[g]);
    w.bytes(v4d::gov::write_gov_header(header, magics));  // gov_size and CRC patched below
    index.push_back({at.gov.offset, step, header.step_count});
    for (size_t s = 0; s < govs[g].steps.size(); ++s, ++step) {
      SectionAt record{w.size(), 0};
      write_step(w, govs[g], s, step);
      record.size = w.size() - record.offset;
      at.steps.push_back(record);
    }
    at.gov.size = w.size() - at.gov.offset;
    w.patch_u64(at.gov.offset + 16, at.gov.size);
    layout.govs.push_back(at);
  }
  layout.index.offset = w.size();
  w.bytes(v4d::gov::write_index(index, magics));
  layout.index.size = w.size() - layout.index.offset;
  layout.footer = {w.size(), v4d::gov::kFooterSize};
  w.bytes(v4d::gov::write_footer({layout.index.offset, static_cast<uint32_t>(layout.index.size)}, magics));
  std::vector<uint8_t> f = w.take();
  refresh_crc(f, layout, Section::kFileHeader);
  for (size_t g = 0; g < layout.govs.size(); ++g) {
    refresh_crc(f, layout, Section::kGovHeader, g);
    for (size_t s = 0; s < layout.govs[g].steps.size(); ++s) refresh_crc(f, layout, Section::kStepRecord, g, s);
  }
  if (layout_out) *layout_out = layout;
  return f;
}

template <class File>
uint32_t step_count(const File& file) {
  uint32_t steps = 0;
  for (const auto& g : file.govs) steps += static_cast<uint32_t>(g.steps.size());
  return steps;
}

void write_mvd_step(v4d::ByteWriter& w, const MvdGov& gov, size_t index, uint32_t step) {
  const MvdStep& s = gov.steps[index];
  v4d::ByteWriter table_bytes;
  for (size_t b = 0; b < s.table.size(); ++b) {
    const bool delta = s.table_coding == 2 && index > 0;
    table_bytes.u32(s.table[b] - (delta ? gov.steps[index - 1].table[b] : 0));
  }
  std::vector<uint8_t> table = table_bytes.take();
  if (s.table_coding != 0) table = deflated(table);
  if (s.coded_table) table = *s.coded_table;
  v4d::ByteWriter kb;
  for (const MvdKeyBlock& k : s.new_keyblocks) {
    kb.u8(k.kind);
    kb.u8(k.coding);
    kb.u16(0);
    kb.u16(static_cast<uint16_t>(k.shape.x));
    kb.u16(static_cast<uint16_t>(k.shape.y));
    kb.u16(static_cast<uint16_t>(k.shape.z));
    kb.u16(0);
    kb.u32(k.last_volume_number);
    if (k.kind == 1) {
      kb.f64(k.value);
    } else {
      kb.u64(k.payload.size());
      kb.bytes(k.payload);
    }
  }
  w.u32(step);
  w.u32(static_cast<uint32_t>(s.new_keyblocks.size()));
  w.u8(s.table_coding);
  w.zeros(3);
  w.u32(static_cast<uint32_t>(table.size()));
  w.u64(kb.size());
  w.u32(0);  // step_crc32
  w.bytes(table);
  w.bytes(kb.data());
}

void write_dllo_step(v4d::ByteWriter& w, v4d::VoxelType type, const DlloStep& s, uint32_t step) {
  v4d::ByteWriter body;
  uint32_t root = 0;
  for (const DlloOctant& o : s.octants) {
    body.varint(o.root - root);
    root = o.root;
    body.varint(o.code);
    body.u8(o.kind);
    if (o.kind == 1) {
      put_value(body, type, o.value);
      body.f32(o.mean);
      body.f32(o.variance);
    } else if (o.kind == 2) {
      body.u8(o.coding);
      body.varint(o.payload.size());
      body.bytes(o.payload);
    }
  }
  if (s.kind == 2) body.bytes(s.dense);
  std::span<const uint8_t> bytes = s.raw_body ? std::span<const uint8_t>(*s.raw_body) : body.data();
  w.u32(step);
  w.u8(s.kind);
  w.zeros(3);
  w.u32(static_cast<uint32_t>(s.octants.size()));
  w.u64(bytes.size());
  w.u32(0);  // record_crc32
  w.bytes(bytes);
}

}  // namespace

void refresh_crc(std::vector<uint8_t>& f, const FileLayout& layout, Section section, size_t gov, size_t step) {
  switch (section) {
    case Section::kFileHeader: write_crc(f, 0, layout.header_size - 4, layout.header_size); break;
    case Section::kGovHeader: {
      const uint64_t o = layout.govs.at(gov).gov.offset;
      write_crc(f, o, o + 44, o + 48);
      break;
    }
    case Section::kStepRecord: {
      const SectionAt& s = layout.govs.at(gov).steps.at(step);
      write_crc(f, s.offset, s.offset + layout.step_crc_at, s.offset + s.size);
      break;
    }
    case Section::kIndex:
      write_crc(f, layout.index.offset, layout.index.offset + layout.index.size - 4,
                layout.index.offset + layout.index.size);
      break;
    case Section::kFooter: write_crc(f, layout.footer.offset, layout.footer.offset + 12, layout.footer.offset + 16); break;
  }
}

std::vector<uint8_t> assemble_mvd(const MvdFile& file, FileLayout* layout) {
  v4d::ByteWriter w;
  start_header(w, kMvdMagic, file.version_minor, file.info.dims);
  w.u32(step_count(file));
  w.u8(static_cast<uint8_t>(file.info.type));
  w.u8(file.error_mode);
  w.u16(static_cast<uint16_t>(file.block.x));
  w.u16(static_cast<uint16_t>(file.block.y));
  w.u16(static_cast<uint16_t>(file.block.z));
  w.u32(file.gov_length);
  w.u32(0);  // reserved0
  w.f64(file.error_bound);
  finish_header(w, file.info);
  auto keyblocks = [](const MvdGov& g) {
    uint32_t n = 0;
    for (const MvdStep& s : g.steps) n += static_cast<uint32_t>(s.new_keyblocks.size());
    return n;
  };
  auto step = [](v4d::ByteWriter& out, const MvdGov& g, size_t s, uint32_t t) { write_mvd_step(out, g, s, t); };
  return assemble_container(w, file.govs, kMvdContainer, 24, keyblocks, step, layout);
}

uint64_t octant_code(uint32_t depth, uint32_t x, uint32_t y, uint32_t z) {
  uint64_t code = uint64_t{1} << (3 * depth);
  for (uint32_t b = 0; b < depth; ++b) {
    code |= uint64_t(4 * ((z >> b) & 1) + 2 * ((y >> b) & 1) + ((x >> b) & 1)) << (3 * b);
  }
  return code;
}

std::vector<uint8_t> assemble_dllo(const DlloFile& file, FileLayout* layout) {
  v4d::ByteWriter w;
  start_header(w, kDlloMagic, file.version_minor, file.info.dims);
  w.u32(step_count(file));
  w.u8(static_cast<uint8_t>(file.info.type));
  w.u8(file.error_mode);
  w.u8(file.root_level);
  w.u8(file.min_leaf_level);
  w.u32(file.gov_length);
  w.f64(file.background);
  w.f64(file.error_bound);
  w.f64(file.variance_threshold);
  finish_header(w, file.info);
  auto octants = [](const DlloGov& g) {
    uint32_t n = 0;
    for (const DlloStep& s : g.steps) n += static_cast<uint32_t>(s.octants.size());
    return n;
  };
  const v4d::VoxelType type = file.info.type;
  auto step = [type](v4d::ByteWriter& out, const DlloGov& g, size_t s, uint32_t t) {
    write_dllo_step(out, type, g.steps[s], t);
  };
  return assemble_container(w, file.govs, kDlloContainer, 20, octants, step, layout);
}

}  // namespace conformance
