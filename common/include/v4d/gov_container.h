// The container both formats share: a format's own file header, then groups of volumes (GOVs),
// then an index of the GOVs and a fixed-size footer that points at it.
//
//     FileHeader | GOV 0 | GOV 1 | ... | GOV n-1 | GovIndex | Footer
//
// Each GOV starts with a 48-byte GovHeader (magic, position, steps, byte size, one count the
// format defines, CRC-32) and holds the format's step records. The index gives O(1) seeking; a
// file cut short or with a damaged index still yields its GOVs by a scan from GovHeader to
// GovHeader, resynchronising on the magic after damage. The formats differ only in their magic
// numbers (spec/mvd.md §GOV, §GovIndex, §Footer; spec/dllo.md refers to the same tables).
#ifndef V4D_GOV_CONTAINER_H_
#define V4D_GOV_CONTAINER_H_

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "v4d/byte_source.h"
#include "v4d/output_sink.h"
#include "v4d/status.h"

namespace v4d::gov {

// What tells one format's container from another's.
struct Magics {
  uint32_t gov = 0;              // GovHeader bytes 0..3, little-endian
  uint32_t index = 0;            // GovIndex bytes 0..3
  std::array<uint8_t, 8> footer{};  // the file's last 8 bytes
};

inline constexpr size_t kGovHeaderSize = 48;
inline constexpr size_t kIndexEntrySize = 16;
inline constexpr size_t kFooterSize = 24;

struct GovHeader {
  uint32_t gov_index = 0;   // position of the GOV in the file (informative)
  uint32_t first_step = 0;
  uint32_t step_count = 0;
  uint64_t gov_size = 0;    // from the GovHeader's first byte through its last step record
  uint32_t item_count = 0;  // the format's count at offset 24 (MVD: KeyBlocks)
};

std::vector<uint8_t> write_gov_header(const GovHeader& g, const Magics& magics);
// Checks magic, reserved bytes, CRC, step_count ≥ 1 and gov_size ≥ 48 + min_step_record·steps.
Result<GovHeader> parse_gov_header(std::span<const uint8_t> bytes, uint64_t offset, const Magics& magics,
                                   uint32_t min_step_record);

struct IndexEntry {
  uint64_t offset = 0;
  uint32_t first_step = 0;
  uint32_t step_count = 0;
};
std::vector<uint8_t> write_index(const std::vector<IndexEntry>& entries, const Magics& magics);
Result<std::vector<IndexEntry>> parse_index(std::span<const uint8_t> bytes, uint64_t offset, const Magics& magics);

struct Footer {
  uint64_t index_offset = 0;
  uint32_t index_size = 0;
};
std::vector<uint8_t> write_footer(const Footer& f, const Magics& magics);
Result<Footer> parse_footer(std::span<const uint8_t> bytes, uint64_t offset, const Magics& magics);

// ---- Reading ----

// What the file header told the reader, against which GOVs are checked.
struct Layout {
  uint64_t header_size = 0;
  uint64_t file_size = 0;
  uint32_t step_count = 0;
  uint32_t gov_length = 0;       // most steps in one GOV
  uint32_t min_step_record = 0;  // bytes of the smallest step record the format has
};

// One GOV as the index or the scan found it.
struct GovSpan {
  uint64_t offset = 0;
  uint64_t size = 0;
  uint32_t first_step = 0;
  uint32_t step_count = 0;
  uint32_t item_count = 0;  // known once the GovHeader was read (always after a scan)
};

// Reads footer and index and checks them against the layout: GOVs in file order from
// header_size, each ending where the next begins (the last at the index), steps contiguous from
// 0 summing to step_count. Any failure is an error (the caller may then scan()).
Result<std::vector<GovSpan>> read_index(ByteSource& source, const Layout& layout, const Magics& magics);

// Finds GOVs without the index: from header_size, each GovHeader that checks out (and whose
// steps follow the previous GOV's) gives the offset of the next; after damage, the scan looks
// for the next GOV magic whose header checks out. Reports only I/O errors.
Result<std::vector<GovSpan>> scan(ByteSource& source, const Layout& layout, const Magics& magics);

// The GOVs from the index, or, when it is unusable and `strict` is false, from a scan.
struct FoundGovs {
  std::vector<GovSpan> govs;
  bool index_rebuilt = false;  // found by scanning
};
Result<FoundGovs> find_govs(ByteSource& source, const Layout& layout, const Magics& magics, bool strict);

// Reads the GovHeader of `span` and checks that it agrees with the span.
Result<GovHeader> read_gov_header(ByteSource& source, const GovSpan& span, const Layout& layout, const Magics& magics);

// ---- Writing ----

// Writes the container GOV by GOV into a sink (the GovHeader, whose size is known only at the
// GOV's end, is overwritten then). What has been written is
// always a readable prefix: a file cut short keeps every GOV completed before the cut.
class Writer {
 public:
  // `sink` must outlive the writer.
  Writer(const Magics& magics, const OutputSink& sink) : magics_(magics), sink_(sink) {}

  Status write_file_header(std::span<const uint8_t> header);
  // Starts a GOV at step first_step (writes a placeholder GovHeader).
  Status begin_gov(uint32_t first_step);
  // Appends step-record bytes to the current GOV.
  Status append(std::span<const uint8_t> bytes);
  // Ends the current GOV, writing its real GovHeader.
  Status end_gov(uint32_t step_count, uint32_t item_count);
  // Writes index and footer. Nothing may follow.
  Status finish();

  uint64_t size() const { return size_; }
  uint32_t gov_count() const { return static_cast<uint32_t>(index_.size()); }

 private:
  Magics magics_;
  const OutputSink& sink_;
  uint64_t size_ = 0;
  bool in_gov_ = false;
  uint64_t gov_offset_ = 0;
  uint32_t gov_first_step_ = 0;
  std::vector<IndexEntry> index_;
};

}  // namespace v4d::gov

#endif  // V4D_GOV_CONTAINER_H_
