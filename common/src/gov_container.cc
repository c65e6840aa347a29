#include "v4d/gov_container.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "v4d/byte_io.h"
#include "v4d/crc32.h"

namespace v4d::gov {
namespace {

void seal(ByteWriter& w) { w.u32(crc32(w.data())); }

constexpr uint64_t kScanChunk = 1 << 20;

Status check_spans(const std::vector<GovSpan>& govs, const Layout& layout) {
  uint64_t end = layout.header_size;
  uint32_t next = 0;
  for (const GovSpan& g : govs) {
    V4D_RETURN_ERROR_IF(g.offset < end, ErrorCode::kCorrupt, "GOV offsets overlap or go backwards",
                        static_cast<int64_t>(g.offset), "gov_offset");
    V4D_RETURN_ERROR_IF(g.offset > layout.file_size || g.size > layout.file_size - g.offset, ErrorCode::kCorrupt,
                        "GOV extends past the end of the file", static_cast<int64_t>(g.offset), "gov_size");
    V4D_RETURN_ERROR_IF(g.first_step < next || g.step_count < 1 || g.step_count > layout.gov_length ||
                            uint64_t{g.first_step} + g.step_count > layout.step_count,
                        ErrorCode::kCorrupt, "GOV steps out of order or out of range",
                        static_cast<int64_t>(g.offset), "gov_first_step");
    end = g.offset + g.size;
    next = g.first_step + g.step_count;
  }
  return ok_status();
}

}  // namespace

std::vector<uint8_t> write_gov_header(const GovHeader& g, const Magics& magics) {
  ByteWriter w;
  w.u32(magics.gov);
  w.u32(g.gov_index);
  w.u32(g.first_step);
  w.u32(g.step_count);
  w.u64(g.gov_size);
  w.u32(g.item_count);
  w.zeros(16);  // reserved
  seal(w);
  return w.take();
}

Result<GovHeader> parse_gov_header(std::span<const uint8_t> bytes, uint64_t offset, const Magics& magics,
                                   uint32_t min_step_record) {
  ByteReader r(bytes.first(std::min(bytes.size(), kGovHeaderSize)), offset);
  GovHeader g;
  const uint32_t magic = r.u32("gov_magic");
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(magic != magics.gov, ErrorCode::kCorrupt, "no GOV header here (bad magic)",
                      static_cast<int64_t>(offset), "gov_magic");
  g.gov_index = r.u32("gov_index");
  g.first_step = r.u32("first_step");
  g.step_count = r.u32("step_count");
  g.gov_size = r.u64("gov_size");
  g.item_count = r.u32("item_count");
  r.skip(16, "reserved");
  (void)r.u32("gov_header_crc32");
  if (!r.ok()) return r.status();
  // The CRC first: damage is then reported as damage, not as whatever field it happened to hit.
  V4D_RETURN_ERROR_IF(!trailing_crc32_ok(bytes.first(kGovHeaderSize)), ErrorCode::kChecksumMismatch,
                      "GOV header CRC-32 does not match", static_cast<int64_t>(offset + 44), "gov_header_crc32");
  ByteReader reserved(bytes.subspan(28, 16), offset + 28);
  for (int i = 0; i < 4; ++i) reserved.reserved_zero(reserved.u32("reserved"), "reserved");
  if (!reserved.ok()) return reserved.status();
  V4D_RETURN_ERROR_IF(g.step_count < 1, ErrorCode::kCorrupt, "a GOV must hold at least one step",
                      static_cast<int64_t>(offset + 12), "step_count");
  V4D_RETURN_ERROR_IF(g.gov_size < kGovHeaderSize + g.step_count * uint64_t{min_step_record}, ErrorCode::kCorrupt,
                      "gov_size too small for its steps", static_cast<int64_t>(offset + 16), "gov_size");
  return g;
}

std::vector<uint8_t> write_index(const std::vector<IndexEntry>& entries, const Magics& magics) {
  ByteWriter w;
  w.u32(magics.index);
  w.u32(static_cast<uint32_t>(entries.size()));
  for (const IndexEntry& e : entries) {
    w.u64(e.offset);
    w.u32(e.first_step);
    w.u32(e.step_count);
  }
  seal(w);
  return w.take();
}

Result<std::vector<IndexEntry>> parse_index(std::span<const uint8_t> bytes, uint64_t offset, const Magics& magics) {
  ByteReader r(bytes, offset);
  const uint32_t magic = r.u32("index_magic");
  const uint32_t count = r.u32("gov_count");
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(magic != magics.index, ErrorCode::kCorrupt, "no GOV index here (bad magic)",
                      static_cast<int64_t>(offset), "index_magic");
  V4D_RETURN_ERROR_IF(bytes.size() != 8 + uint64_t{count} * kIndexEntrySize + 4, ErrorCode::kCorrupt,
                      "index_size does not match gov_count", static_cast<int64_t>(offset + 4), "gov_count");
  V4D_RETURN_ERROR_IF(!trailing_crc32_ok(bytes), ErrorCode::kChecksumMismatch, "GOV index CRC-32 does not match",
                      static_cast<int64_t>(offset + bytes.size() - 4), "index_crc32");
  std::vector<IndexEntry> entries(count);
  for (IndexEntry& e : entries) {
    e.offset = r.u64("gov_offset");
    e.first_step = r.u32("gov_first_step");
    e.step_count = r.u32("gov_step_count");
  }
  if (!r.ok()) return r.status();
  return entries;
}

std::vector<uint8_t> write_footer(const Footer& f, const Magics& magics) {
  ByteWriter w;
  w.u64(f.index_offset);
  w.u32(f.index_size);
  w.u32(crc32(w.data()));
  w.bytes(magics.footer);
  return w.take();
}

Result<Footer> parse_footer(std::span<const uint8_t> bytes, uint64_t offset, const Magics& magics) {
  V4D_RETURN_ERROR_IF(bytes.size() != kFooterSize, ErrorCode::kTruncated, "no room for a footer",
                      static_cast<int64_t>(offset), "footer");
  V4D_RETURN_ERROR_IF(std::memcmp(bytes.data() + 16, magics.footer.data(), 8) != 0, ErrorCode::kCorrupt,
                      "no footer (the file does not end with the footer magic)", static_cast<int64_t>(offset + 16),
                      "footer_magic");
  V4D_RETURN_ERROR_IF(!trailing_crc32_ok(bytes.first(16)), ErrorCode::kChecksumMismatch, "footer CRC-32 does not match",
                      static_cast<int64_t>(offset + 12), "footer_crc32");
  ByteReader r(bytes, offset);
  Footer f;
  f.index_offset = r.u64("index_offset");
  f.index_size = r.u32("index_size");
  return f;
}

Result<std::vector<GovSpan>> read_index(ByteSource& source, const Layout& layout, const Magics& magics) {
  const uint64_t size = layout.file_size;
  V4D_RETURN_ERROR_IF(size < layout.header_size + kFooterSize, ErrorCode::kTruncated, "no room for a footer",
                      static_cast<int64_t>(size), "footer");
  V4D_ASSIGN_OR_RETURN(auto footer_bytes, read_range(source, size - kFooterSize, kFooterSize));
  V4D_ASSIGN_OR_RETURN(Footer footer, parse_footer(footer_bytes, size - kFooterSize, magics));
  V4D_RETURN_ERROR_IF(footer.index_offset < layout.header_size || footer.index_offset > size - kFooterSize ||
                          footer.index_size != size - kFooterSize - footer.index_offset,
                      ErrorCode::kCorrupt, "GOV index offset or size out of range",
                      static_cast<int64_t>(size - kFooterSize), "index_offset");
  V4D_ASSIGN_OR_RETURN(auto index_bytes, read_range(source, footer.index_offset, footer.index_size));
  V4D_ASSIGN_OR_RETURN(auto entries, parse_index(index_bytes, footer.index_offset, magics));
  std::vector<GovSpan> govs;
  for (size_t i = 0; i < entries.size(); ++i) {
    GovSpan g;
    g.offset = entries[i].offset;
    g.first_step = entries[i].first_step;
    g.step_count = entries[i].step_count;
    const uint64_t end = i + 1 < entries.size() ? entries[i + 1].offset : footer.index_offset;
    g.size = end >= g.offset ? end - g.offset : 0;
    govs.push_back(g);
  }
  V4D_RETURN_ERROR_IF(!govs.empty() && govs[0].offset != layout.header_size, ErrorCode::kCorrupt,
                      "the first GOV does not follow the header", static_cast<int64_t>(footer.index_offset + 8),
                      "gov_offset");
  V4D_RETURN_IF_ERROR(check_spans(govs, layout));
  uint64_t steps = 0;
  for (const GovSpan& g : govs) steps += g.step_count;
  V4D_RETURN_ERROR_IF(steps != layout.step_count, ErrorCode::kCorrupt,
                      "the GOV index covers " + std::to_string(steps) + " of " + std::to_string(layout.step_count) +
                          " steps",
                      static_cast<int64_t>(footer.index_offset), "gov_count");
  return govs;
}

Result<std::vector<GovSpan>> scan(ByteSource& source, const Layout& layout, const Magics& magics) {
  std::vector<GovSpan> govs;
  uint64_t pos = layout.header_size;
  uint32_t expected_step = 0;
  uint8_t magic[4];
  for (int b = 0; b < 4; ++b) magic[b] = static_cast<uint8_t>(magics.gov >> (8 * b));
  std::vector<uint8_t> buf;
  while (pos + kGovHeaderSize <= layout.file_size) {
    V4D_ASSIGN_OR_RETURN(auto head, read_range(source, pos, kGovHeaderSize));
    auto g = parse_gov_header(head, pos, magics, layout.min_step_record);
    if (g.ok() && g->gov_size <= layout.file_size - pos && g->first_step >= expected_step &&
        g->step_count <= layout.gov_length && uint64_t{g->first_step} + g->step_count <= layout.step_count) {
      govs.push_back({pos, g->gov_size, g->first_step, g->step_count, g->item_count});
      expected_step = g->first_step + g->step_count;
      pos += g->gov_size;
      continue;
    }
    // Resynchronise: the next magic at or after pos + 1.
    uint64_t from = pos + 1;
    bool found = false;
    while (from + 4 <= layout.file_size && !found) {
      const uint64_t n = std::min<uint64_t>(kScanChunk, layout.file_size - from);
      buf.resize(n);
      V4D_RETURN_IF_ERROR(source.read(from, buf));
      for (uint64_t i = 0; i + 4 <= n; ++i) {
        if (std::memcmp(buf.data() + i, magic, 4) == 0) {
          pos = from + i;
          found = true;
          break;
        }
      }
      if (!found) from += n > 3 ? n - 3 : n;  // overlap so a magic across chunks is seen
    }
    if (!found) break;
  }
  return govs;
}

Result<FoundGovs> find_govs(ByteSource& source, const Layout& layout, const Magics& magics, bool strict) {
  auto indexed = read_index(source, layout, magics);
  if (indexed.ok()) return FoundGovs{std::move(indexed).value(), false};
  if (strict) return indexed.status();
  V4D_ASSIGN_OR_RETURN(auto scanned, scan(source, layout, magics));
  return FoundGovs{std::move(scanned), true};
}

Result<GovHeader> read_gov_header(ByteSource& source, const GovSpan& span, const Layout& layout, const Magics& magics) {
  V4D_ASSIGN_OR_RETURN(auto head, read_range(source, span.offset, kGovHeaderSize));
  V4D_ASSIGN_OR_RETURN(GovHeader h, parse_gov_header(head, span.offset, magics, layout.min_step_record));
  V4D_RETURN_ERROR_IF(h.first_step != span.first_step || h.step_count != span.step_count || h.gov_size != span.size,
                      ErrorCode::kCorrupt, "GOV header disagrees with the GOV index", static_cast<int64_t>(span.offset),
                      "gov_header");
  return h;
}

Status Writer::write_file_header(std::span<const uint8_t> header) {
  V4D_RETURN_ERROR_IF(size_ != 0, ErrorCode::kInternal, "the file header comes first");
  V4D_RETURN_IF_ERROR(sink_.append(header));
  size_ = header.size();
  return ok_status();
}

Status Writer::begin_gov(uint32_t first_step) {
  V4D_RETURN_ERROR_IF(in_gov_ || size_ == 0, ErrorCode::kInternal, "begin_gov out of order");
  const std::vector<uint8_t> placeholder(kGovHeaderSize, 0);
  V4D_RETURN_IF_ERROR(sink_.append(placeholder));
  in_gov_ = true;
  gov_offset_ = size_;
  gov_first_step_ = first_step;
  size_ += kGovHeaderSize;
  return ok_status();
}

Status Writer::append(std::span<const uint8_t> bytes) {
  V4D_RETURN_ERROR_IF(!in_gov_, ErrorCode::kInternal, "step records belong in a GOV");
  V4D_RETURN_IF_ERROR(sink_.append(bytes));
  size_ += bytes.size();
  return ok_status();
}

Status Writer::end_gov(uint32_t step_count, uint32_t item_count) {
  V4D_RETURN_ERROR_IF(!in_gov_, ErrorCode::kInternal, "end_gov without begin_gov");
  GovHeader g;
  g.gov_index = static_cast<uint32_t>(index_.size());
  g.first_step = gov_first_step_;
  g.step_count = step_count;
  g.gov_size = size_ - gov_offset_;
  g.item_count = item_count;
  V4D_RETURN_IF_ERROR(sink_.overwrite(gov_offset_, write_gov_header(g, magics_)));
  index_.push_back({gov_offset_, gov_first_step_, step_count});
  in_gov_ = false;
  return ok_status();
}

Status Writer::finish() {
  V4D_RETURN_ERROR_IF(in_gov_, ErrorCode::kInternal, "finish inside a GOV");
  const auto index = write_index(index_, magics_);
  V4D_RETURN_IF_ERROR(sink_.append(index));
  const auto footer = write_footer({size_, static_cast<uint32_t>(index.size())}, magics_);
  V4D_RETURN_IF_ERROR(sink_.append(footer));
  size_ += index.size() + footer.size();
  return ok_status();
}

}  // namespace v4d::gov
