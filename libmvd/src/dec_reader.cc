#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "format.h"
#include "mvd/reader.h"
#include "v4d/byte_buffer.h"
#include "v4d/checked_math.h"
#include "v4d/crc32.h"
#include "v4d/deflate.h"
#include "v4d/thread_pool.h"

namespace mvd {

using format::BlockGrid;
using v4d::ByteReader;
using v4d::ErrorCode;
using v4d::Status;

namespace {

struct LiveKeyBlock {
  KeyBlockKind kind = KeyBlockKind::kVoxels;
  v4d::Dims shape;
  double value = 0;
  v4d::ByteBuffer voxels;
  // kVoxels: how they were coded and where in the file, so that the next GOV's KeyBlocks can be
  // recognized as this one (carry_from).
  v4d::BlockCoding coding = v4d::BlockCoding::kRaw;
  uint64_t payload_offset = 0, payload_size = 0;
  uint64_t content = kEmptyContent;  // StepFrame::content
  uint32_t first_use = 0;
  uint32_t last_volume_number = 0;
  bool live = false;
};

// The content id of KeyBlock `index` of the GOV whose first step is `first_step`, decoded from
// its own payload (StepFrame::content).
uint64_t content_id(uint32_t first_step, uint32_t index) { return uint64_t{first_step} << 32 | index; }
constexpr uint32_t kNoKeyBlock = 0xFFFFFFFF;

}  // namespace

struct Reader::State {
  std::unique_ptr<v4d::ByteSource> source;
  ReaderOptions options;
  FileInfo info;
  std::unique_ptr<BlockGrid> grid;
  size_t voxel_size = 0;

  // Position in the stream.
  int64_t gov = -1;           // index into info.govs of the loaded GOV
  uint64_t record_offset = 0;  // file offset of the next step record
  uint32_t next_step = 0;
  bool have_frame = false;    // `table` holds a decoded step
  std::vector<LiveKeyBlock> keyblocks;
  uint32_t defined = 0;  // KeyBlocks defined so far in the loaded GOV
  std::vector<uint32_t> table, previous_table;
  std::vector<uint64_t> content, previous_content;
  std::vector<uint8_t> changed;
  // While next() reads on from one GOV into the next: the GOV before's KeyBlocks and the table
  // of its last step, whose decoded voxels the new GOV's first KeyBlocks may carry over
  // (carry_from). Empty otherwise.
  struct Before {
    std::vector<LiveKeyBlock> keyblocks;
    std::vector<uint32_t> table;
    std::vector<uint32_t> taken_by;  // per KeyBlock: the new one its voxels moved to, or kNoKeyBlock
  } before;
  std::vector<uint64_t> first_location;  // per new KeyBlock of the record being read
  std::vector<uint8_t> old_payload;       // carry_from's
  StepFrame frame;
  // Buffers of released KeyBlocks, handed to new ones: streaming then neither churns the
  // allocator nor gives pages back to the kernel only to fault them in again. Together with the
  // live KeyBlocks they never exceed the live pool's peak.
  std::vector<v4d::ByteBuffer> spare;
  v4d::ByteBuffer record;  // the current step record's table and KeyBlocks

  void recycle(v4d::ByteBuffer& b) {
    if (b.capacity() > 0) spare.push_back(std::move(b));
    b = v4d::ByteBuffer();
  }
  void drop_before() {
    for (LiveKeyBlock& k : before.keyblocks) recycle(k.voxels);
    before.keyblocks.clear();
    before.table.clear();
  }
  bool carry_from(uint64_t location, uint32_t k, const format::KeyBlockRecordHeader& h, std::span<const uint8_t> payload);
  v4d::ByteBuffer take_buffer(size_t bytes) {
    v4d::ByteBuffer b;
    if (!spare.empty()) {
      b = std::move(spare.back());
      spare.pop_back();
    }
    b.resize(bytes);  // no zeroing: the decoder writes every byte
    return b;
  }

  v4d::gov::Layout layout() const;
  Status load_gov(size_t g);
  Status read_step_record(uint32_t live_from);
  void invalidate() {
    gov = -1;
    have_frame = false;
  }
};

namespace {

Status table_entry_error(uint64_t offset, const std::string& message) {
  return Status(ErrorCode::kCorrupt, message, static_cast<int64_t>(offset), "table");
}

std::vector<GovInfo> gov_infos(const std::vector<v4d::gov::GovSpan>& spans) {
  std::vector<GovInfo> govs;
  govs.reserve(spans.size());
  for (const auto& g : spans) govs.push_back({g.offset, g.size, g.first_step, g.step_count, g.item_count});
  return govs;
}

}  // namespace

v4d::gov::Layout Reader::State::layout() const {
  return {info.header_size, info.file_size, info.step_count, info.gov_length, format::kStepRecordHeaderSize};
}

Status Reader::State::load_gov(size_t g) {
  invalidate();
  const GovInfo& info_g = info.govs[g];
  const v4d::gov::GovSpan span{info_g.offset, info_g.size, info_g.first_step, info_g.step_count, 0};
  V4D_ASSIGN_OR_RETURN(v4d::gov::GovHeader h, v4d::gov::read_gov_header(*source, span, layout(), format::kMagics));
  const uint32_t keyblock_count = h.item_count;
  // Every KeyBlock record is at least 24 bytes: a count the GOV cannot hold is corrupt.
  V4D_RETURN_ERROR_IF(uint64_t{keyblock_count} * format::kKeyBlockRecordHeaderSize > h.gov_size,
                      ErrorCode::kCorrupt, "keyblock_count exceeds what the GOV can hold",
                      static_cast<int64_t>(info_g.offset + 24), "keyblock_count");
  info.govs[g].keyblock_count = keyblock_count;
  for (LiveKeyBlock& k : keyblocks) recycle(k.voxels);
  keyblocks.clear();
  keyblocks.resize(keyblock_count);
  defined = 0;
  gov = static_cast<int64_t>(g);
  record_offset = info_g.offset + format::kGovHeaderSize;
  next_step = h.first_step;
  return v4d::ok_status();
}

// Reads the step record at record_offset (step next_step). KeyBlocks whose last volume number is
// before `live_from` are validated but their payloads skipped (a seek that will not need them);
// 0 decodes every payload.
Status Reader::State::read_step_record(uint32_t live_from) {
  // `before` serves this record only (next() fills it for a GOV's first step).
  struct DropBefore {
    State& s;
    ~DropBefore() { s.drop_before(); }
  } drop_before_on_return{*this};
  const GovInfo& g = info.govs[static_cast<size_t>(gov)];
  const uint64_t gov_end = g.offset + g.size;
  const uint64_t at = record_offset;
  V4D_RETURN_ERROR_IF(at + format::kStepRecordHeaderSize > gov_end, ErrorCode::kCorrupt,
                      "step record runs past the end of its GOV", static_cast<int64_t>(at), "step");
  V4D_ASSIGN_OR_RETURN(auto head, v4d::read_range(*source, at, format::kStepRecordHeaderSize));
  V4D_ASSIGN_OR_RETURN(format::StepRecordHeader s, format::parse_step_record_header(head, at));
  V4D_RETURN_ERROR_IF(s.step != next_step, ErrorCode::kCorrupt,
                      "step record for step " + std::to_string(s.step) + " where step " +
                          std::to_string(next_step) + " belongs",
                      static_cast<int64_t>(at), "step");
  const uint64_t body = at + format::kStepRecordHeaderSize;
  V4D_RETURN_ERROR_IF(s.table_size > gov_end - body, ErrorCode::kCorrupt, "the step's table runs past the end of its GOV",
                      static_cast<int64_t>(at + 12), "table_size");
  V4D_RETURN_ERROR_IF(s.keyblocks_size > gov_end - body - s.table_size, ErrorCode::kCorrupt,
                      "the step's KeyBlock records run past the end of its GOV", static_cast<int64_t>(at + 16),
                      "keyblocks_size");
  V4D_RETURN_ERROR_IF(s.step + 1 == g.first_step + g.step_count && body + s.table_size + s.keyblocks_size != gov_end,
                      ErrorCode::kCorrupt, "the last step record does not end its GOV",
                      static_cast<int64_t>(at + 16), "keyblocks_size");
  V4D_RETURN_ERROR_IF(s.new_keyblock_count > keyblocks.size() - defined ||
                          uint64_t{s.new_keyblock_count} * format::kKeyBlockRecordHeaderSize > s.keyblocks_size,
                      ErrorCode::kCorrupt, "new_keyblock_count out of range", static_cast<int64_t>(at + 4),
                      "new_keyblock_count");
  // The record's bytes (sizes checked against the GOV, which lies inside the file, above), in a
  // buffer kept from step to step.
  record.resize(static_cast<size_t>(uint64_t{s.table_size} + s.keyblocks_size));
  V4D_RETURN_IF_ERROR(source->read(body, record));
  const std::span<const uint8_t> payload(record);
  uint32_t crc = v4d::crc32(std::span(head).first(24));
  crc = v4d::crc32(payload, crc);
  V4D_RETURN_ERROR_IF(crc != s.crc, ErrorCode::kChecksumMismatch,
                      "step " + std::to_string(s.step) + " CRC-32 does not match", static_cast<int64_t>(at + 24),
                      "step_crc32");

  // The table.
  const uint64_t nb = grid->block_count();
  const uint64_t raw_size = nb * 4;
  std::vector<uint8_t> raw;
  const auto coded = payload.first(s.table_size);
  // An inflated table is at most 1032 times its deflated size: refuse bigger claims before
  // allocating (a hostile grid of 1-voxel blocks could otherwise ask for gigabytes).
  V4D_RETURN_ERROR_IF(s.table_coding != format::TableCoding::kRaw && raw_size > uint64_t{s.table_size} * 1032 + 1024,
                      ErrorCode::kCorrupt, "the table cannot inflate to the block grid's size",
                      static_cast<int64_t>(at + 12), "table_size");
  if (s.table_coding == format::TableCoding::kRaw) {
    V4D_RETURN_ERROR_IF(coded.size() != raw_size, ErrorCode::kCorrupt, "raw table has the wrong size",
                        static_cast<int64_t>(at + 12), "table_size");
    raw.assign(coded.begin(), coded.end());
  } else {
    V4D_RETURN_ERROR_IF(s.table_coding == format::TableCoding::kDeflateDelta && next_step == g.first_step,
                        ErrorCode::kCorrupt, "a GOV's first table cannot be a delta", static_cast<int64_t>(at + 8),
                        "table_coding");
    raw.resize(raw_size);
    V4D_RETURN_IF_ERROR(v4d::inflate_exact(coded, raw, body));
  }
  previous_table.swap(table);
  table.resize(nb);
  const bool delta = s.table_coding == format::TableCoding::kDeflateDelta;
  for (uint64_t i = 0; i < nb; ++i) {
    uint32_t e;
    std::memcpy(&e, raw.data() + 4 * i, 4);
    table[i] = delta ? e + previous_table[i] : e;
  }

  // Release KeyBlocks whose last volume number has passed.
  for (LiveKeyBlock& k : keyblocks) {
    if (k.live && k.last_volume_number < s.step) {
      k.live = false;
      recycle(k.voxels);
    }
  }

  // Table entries: empty, a live KeyBlock, or the next new one in order of first use.
  const uint32_t first_new = defined, end_new = defined + s.new_keyblock_count;
  uint32_t expected_new = first_new;
  first_location.resize(s.new_keyblock_count);
  for (uint64_t i = 0; i < nb; ++i) {
    const uint32_t e = table[i];
    if (e == format::kEmptyBlock) continue;
    if (e >= first_new) {
      if (e == expected_new && e < end_new) {
        first_location[e - first_new] = i;
        ++expected_new;
        continue;
      }
      if (e < expected_new) continue;
      return table_entry_error(body, "table entry " + std::to_string(i) + " = " + std::to_string(e) +
                                         ": KeyBlock index out of range or out of first-use order");
    }
    if (!keyblocks[e].live) {
      return table_entry_error(body, "table entry " + std::to_string(i) + " references KeyBlock " +
                                         std::to_string(e) + ", released after its last volume number");
    }
  }
  V4D_RETURN_ERROR_IF(expected_new != end_new, ErrorCode::kCorrupt,
                      "a new KeyBlock of step " + std::to_string(s.step) + " is never used there",
                      static_cast<int64_t>(at + 4), "new_keyblock_count");

  // The new KeyBlocks: headers checked in order, then the payloads decoded in parallel (each into
  // its own KeyBlock, so the result does not depend on the thread count).
  ByteReader r(payload.subspan(s.table_size), body + s.table_size);
  const uint64_t last_step = uint64_t{g.first_step} + g.step_count - 1;
  struct PendingPayload {
    uint32_t keyblock;
    v4d::BlockCoding coding;
    std::span<const uint8_t> bytes;
    uint64_t offset;
  };
  std::vector<PendingPayload> pending;
  uint32_t carried = 0;
  for (uint32_t k = first_new; k < end_new; ++k) {
    const uint64_t record_at = r.offset();
    format::KeyBlockRecordHeader h = format::read_keyblock_record_header(r, info.block);
    if (!r.ok()) return r.status();
    V4D_RETURN_ERROR_IF(h.last_volume_number < s.step || h.last_volume_number > last_step, ErrorCode::kCorrupt,
                        "last volume number " + std::to_string(h.last_volume_number) + " outside steps " +
                            std::to_string(s.step) + ".." + std::to_string(last_step),
                        static_cast<int64_t>(record_at + 12), "last_volume_number");
    LiveKeyBlock& kb = keyblocks[k];
    kb.kind = static_cast<KeyBlockKind>(h.kind);
    kb.shape = h.shape;
    kb.first_use = s.step;
    kb.last_volume_number = h.last_volume_number;
    kb.live = true;
    if (h.kind == format::KeyBlockKind::kHomogeneous) {
      V4D_RETURN_ERROR_IF(!v4d::is_voxel_value(h.value, info.volume.type), ErrorCode::kCorrupt,
                          "homogeneous value is not a voxel value", static_cast<int64_t>(record_at + 16),
                          "keyblock_value");
      kb.value = h.value;
      kb.content = content_id(g.first_step, k);
      carried += carry_from(first_location[k - first_new], k, h, {});
    } else {
      V4D_RETURN_ERROR_IF(h.payload_size > r.remaining(), ErrorCode::kCorrupt,
                          "KeyBlock payload runs past its step record", static_cast<int64_t>(record_at + 16),
                          "payload_size");
      V4D_RETURN_ERROR_IF(h.shape.voxel_count() * voxel_size >
                              v4d::max_decoded_bytes(h.coding, h.payload_size, info.volume.type),
                          ErrorCode::kCorrupt, "KeyBlock payload too small for its shape",
                          static_cast<int64_t>(record_at + 16), "payload_size");
      kb.coding = h.coding;
      kb.payload_offset = r.offset(), kb.payload_size = h.payload_size;
      auto bytes = r.bytes(static_cast<size_t>(h.payload_size), "payload");
      kb.content = content_id(g.first_step, k);
      if (carry_from(first_location[k - first_new], k, h, bytes)) {
        ++carried;
      } else if (h.last_volume_number >= live_from) {
        // A seek skips the payloads of KeyBlocks released before its target step: they stay
        // live (for validating the tables on the way) but are never decoded.
        pending.push_back({k, h.coding, bytes, record_at + format::kKeyBlockRecordHeaderSize});
      }
    }
  }
  drop_before();  // the voxels not carried over, for the buffers of the payloads to decode
  std::vector<Status> decoded(pending.size());
  for (const PendingPayload& p : pending) {
    LiveKeyBlock& kb = keyblocks[p.keyblock];
    kb.voxels = take_buffer(kb.shape.voxel_count() * voxel_size);
  }
  v4d::default_thread_pool().parallel_for(pending.size(), [&](size_t i) {
    const PendingPayload& p = pending[i];
    LiveKeyBlock& kb = keyblocks[p.keyblock];
    decoded[i] = v4d::decode_block(p.coding, info.volume.type, kb.shape, p.bytes, kb.voxels, p.offset);
  });
  for (const Status& st : decoded) V4D_RETURN_IF_ERROR(st);
  V4D_RETURN_ERROR_IF(r.remaining() != 0, ErrorCode::kCorrupt, "bytes left after the step's KeyBlocks",
                      static_cast<int64_t>(r.offset()), "keyblocks_size");
  defined = end_new;
  frame.record_size = format::kStepRecordHeaderSize + s.table_size + s.keyblocks_size;
  frame.carried = carried;
  frame.new_homogeneous = frame.new_voxels = 0;
  for (uint32_t k = first_new; k < end_new; ++k) {
    (keyblocks[k].kind == KeyBlockKind::kHomogeneous ? frame.new_homogeneous : frame.new_voxels)++;
  }

  // Every referenced KeyBlock must have the shape of its location.
  for (uint64_t i = 0; i < nb; ++i) {
    const uint32_t e = table[i];
    if (e == format::kEmptyBlock) continue;
    V4D_RETURN_ERROR_IF(keyblocks[e].shape != grid->shape(i), ErrorCode::kCorrupt,
                        "table entry " + std::to_string(i) + ": KeyBlock " + std::to_string(e) +
                            " has another shape than its block",
                        static_cast<int64_t>(body), "table");
  }
  previous_content.swap(content);
  content.resize(nb);
  for (uint64_t i = 0; i < nb; ++i) content[i] = table[i] == format::kEmptyBlock ? kEmptyContent : keyblocks[table[i]].content;
  record_offset = body + s.table_size + s.keyblocks_size;
  ++next_step;
  return v4d::ok_status();
}

// Whether new KeyBlock k (record header h, payload bytes), first used at `location`, is the
// KeyBlock of the GOV before that the step before showed there: of the same kind and shape, and
// of the same value or of the same coding and payload bytes, which decode to the same voxels.
// Then it takes that one's content id and decoded voxels instead of decoding its payload. On a
// coherent series most KeyBlocks of a GOV's first step are so (the reference encoder codes the
// same voxels to the same bytes), and reading on into a GOV then costs what a step within it does.
bool Reader::State::carry_from(uint64_t location, uint32_t k, const format::KeyBlockRecordHeader& h,
                               std::span<const uint8_t> payload) {
  if (before.table.empty()) return false;
  const uint32_t e = before.table[location];
  if (e == format::kEmptyBlock) return false;
  LiveKeyBlock& old = before.keyblocks[e];  // checked live when the step before was read
  LiveKeyBlock& kb = keyblocks[k];
  if (!old.live || old.kind != kb.kind || old.shape != kb.shape) return false;
  if (kb.kind == KeyBlockKind::kHomogeneous) {
    if (std::memcmp(&old.value, &kb.value, sizeof kb.value) != 0) return false;
  } else {
    // The old payload is read again from the file: only at a GOV start, and only where the
    // coding and size already agree, where keeping every KeyBlock's bytes would copy them all.
    if (old.coding != h.coding || old.payload_size != payload.size()) return false;
    if (!v4d::holds_bytes_at(*source, old.payload_offset, payload, old_payload)) return false;
    if (uint32_t taker = before.taken_by[e]; taker != kNoKeyBlock) {
      kb.voxels = keyblocks[taker].voxels;  // a second KeyBlock repeats it: only a hostile file
    } else {
      if (old.voxels.size() != kb.shape.voxel_count() * voxel_size) return false;
      kb.voxels = std::move(old.voxels);
      before.taken_by[e] = k;
    }
  }
  kb.content = old.content;
  return true;
}

Reader::Reader(std::unique_ptr<State> state) : state_(std::move(state)) {}
Reader::~Reader() = default;

v4d::Result<std::unique_ptr<Reader>> Reader::open(const std::filesystem::path& path, const ReaderOptions& options) {
  return v4d::open_path<Reader>(path, options);
}

v4d::Result<std::unique_ptr<Reader>> Reader::open(std::unique_ptr<v4d::ByteSource> source,
                                                  const ReaderOptions& options) {
  auto st = std::make_unique<State>();
  st->options = options;
  st->info.file_size = source->size();
  st->source = std::move(source);
  V4D_ASSIGN_OR_RETURN(auto fixed, v4d::read_range(*st->source, 0, format::kHeaderFixedSize));
  V4D_ASSIGN_OR_RETURN(uint32_t header_size, format::parse_header_size(fixed));
  V4D_ASSIGN_OR_RETURN(auto header_bytes, v4d::read_range(*st->source, 0, header_size));
  V4D_ASSIGN_OR_RETURN(format::FileHeader h, format::parse_file_header(header_bytes));
  st->info.volume = h.info;
  st->info.step_count = h.step_count;
  st->info.error_mode = h.error_mode;
  st->info.error_bound = h.error_bound;
  st->info.block = h.block;
  st->info.gov_length = h.gov_length;
  st->info.header_size = header_size;
  st->info.version_minor = static_cast<uint16_t>(header_bytes[10] | (header_bytes[11] << 8));
  st->voxel_size = v4d::voxel_size(h.info.type);
  const uint64_t limit = v4d::effective_max_volume_bytes({options.max_volume_bytes, false});
  V4D_RETURN_ERROR_IF(h.info.volume_bytes() > limit, ErrorCode::kLimitExceeded,
                      "one volume needs " + std::to_string(h.info.volume_bytes()) + " bytes, above the limit of " +
                          std::to_string(limit),
                      16, "dims");
  st->grid = std::make_unique<BlockGrid>(h.info.dims, h.block);
  V4D_ASSIGN_OR_RETURN(auto found, v4d::gov::find_govs(*st->source, st->layout(), format::kMagics, options.strict));
  st->info.govs = gov_infos(found.govs);
  st->info.index_rebuilt = found.index_rebuilt;
  return std::unique_ptr<Reader>(new Reader(std::move(st)));
}

const FileInfo& Reader::info() const { return state_->info; }
uint64_t Reader::block_count() const { return state_->grid->block_count(); }
v4d::Dims Reader::block_origin(uint64_t location) const { return state_->grid->origin(location); }
v4d::Dims Reader::block_shape(uint64_t location) const { return state_->grid->shape(location); }

Status Reader::seek(uint32_t t) {
  State& s = *state_;
  V4D_RETURN_ERROR_IF(t >= s.info.step_count, ErrorCode::kNotFound,
                      "step " + std::to_string(t) + " of " + std::to_string(s.info.step_count));
  auto it = std::upper_bound(s.info.govs.begin(), s.info.govs.end(), t,
                             [](uint32_t step, const GovInfo& g) { return step < g.first_step; });
  V4D_RETURN_ERROR_IF(it == s.info.govs.begin() || t >= std::prev(it)->first_step + std::prev(it)->step_count,
                      ErrorCode::kNotFound, "step " + std::to_string(t) + " is in a GOV lost to damage");
  const size_t g = static_cast<size_t>(std::prev(it) - s.info.govs.begin());
  const bool continue_here = s.gov == static_cast<int64_t>(g) && s.next_step <= t;
  if (!continue_here) {
    Status loaded = s.load_gov(g);
    if (!loaded.ok()) {
      s.invalidate();
      return loaded;
    }
  }
  // Decode the records before t, keeping only the KeyBlocks still live at t.
  while (s.next_step < t) {
    Status read = s.read_step_record(t);
    if (!read.ok()) {
      s.invalidate();
      return read;
    }
    s.have_frame = true;
  }
  return v4d::ok_status();
}

v4d::Result<const StepFrame*> Reader::next() {
  State& s = *state_;
  if (s.next_step >= s.info.step_count) {
    return Status(ErrorCode::kNotFound, "no step after " + std::to_string(s.info.step_count - 1));
  }
  const bool in_gov = s.gov >= 0 && s.next_step < s.info.govs[static_cast<size_t>(s.gov)].first_step +
                                                     s.info.govs[static_cast<size_t>(s.gov)].step_count;
  if (!in_gov) {
    const uint32_t t = s.next_step;
    const bool had_frame = s.have_frame;
    // Reading on from the step before, the last of its GOV: its KeyBlocks stay for carry_from.
    if (had_frame && s.gov >= 0) {
      s.before.keyblocks.swap(s.keyblocks);
      s.before.table = s.table;
      s.before.taken_by.assign(s.before.keyblocks.size(), kNoKeyBlock);
    }
    if (Status sought = seek(t); !sought.ok()) {
      s.drop_before();
      return sought;
    }
    s.have_frame = had_frame;  // the previous table stays, for the changed flags
  }
  const bool compare = s.have_frame;
  Status read = s.read_step_record(0);
  if (!read.ok()) {
    s.invalidate();
    return read;
  }
  const uint64_t nb = s.grid->block_count();
  s.changed.assign(nb, 1);
  if (compare) {
    for (uint64_t i = 0; i < nb; ++i) s.changed[i] = s.content[i] != s.previous_content[i];
  }
  s.have_frame = true;
  s.frame.step = s.next_step - 1;
  s.frame.gov = static_cast<uint32_t>(s.gov);
  s.frame.table = s.table;
  s.frame.content = s.content;
  s.frame.changed = s.changed;
  return &s.frame;
}

v4d::Result<KeyBlockView> Reader::keyblock(uint32_t index) const {
  const State& s = *state_;
  V4D_RETURN_ERROR_IF(index >= s.keyblocks.size() || !s.keyblocks[index].live, ErrorCode::kNotFound,
                      "KeyBlock " + std::to_string(index) + " is not live");
  const LiveKeyBlock& k = s.keyblocks[index];
  return KeyBlockView{k.kind, k.shape, k.value, k.voxels, k.first_use, k.last_volume_number};
}

namespace {
// Block rows are short (32 bytes for 16 u16 voxels): copied in 16-byte moves the compiler
// inlines rather than through a call to memcpy per row.
inline void copy_row(uint8_t* dst, const uint8_t* src, size_t n) {
  size_t i = 0;
  for (; i + 16 <= n; i += 16) std::memcpy(dst + i, src + i, 16);
  if (i < n) std::memcpy(dst + i, src + i, n - i);
}
}  // namespace

Status Reader::reconstruct(v4d::Volume& out) const { return reconstruct_over(out, {}); }

Status Reader::reconstruct_over(v4d::Volume& out, std::span<const uint64_t> held) const {
  const State& s = *state_;
  V4D_RETURN_ERROR_IF(!s.have_frame || s.gov < 0, ErrorCode::kInvalidArgument, "no step decoded yet");
  const v4d::VolumeInfo& info = s.info.volume;
  const bool over = out.dims() == info.dims && out.type() == info.type && held.size() == s.grid->block_count();
  if (!over) out.reshape(info.dims, info.type);
  const size_t vs = s.voxel_size;
  uint8_t* dst = out.bytes().data();
  const v4d::Dims d = info.dims;
  static constexpr uint8_t kZeroRow[format::kMaxBlockEdge * 4] = {};
  auto copy_block = [&](size_t b) {
    const v4d::Dims o = s.grid->origin(b), sh = s.grid->shape(b);
    const uint32_t e = s.table[b];
    const size_t row_bytes = sh.x * vs;
    // Rows of voxels, or one row repeated (stride 0) for empty and homogeneous blocks.
    const uint8_t* src = kZeroRow;
    size_t stride = 0;
    uint8_t fill[format::kMaxBlockEdge * 4];
    if (e != kEmptyBlock && s.keyblocks[e].kind == KeyBlockKind::kVoxels) {
      src = s.keyblocks[e].voxels.data();
      stride = row_bytes;
    } else if (e != kEmptyBlock) {
      v4d::visit_voxel_type(info.type, [&](auto tag) {
        using T = decltype(tag);
        const T v = static_cast<T>(s.keyblocks[e].value);
        for (uint32_t x = 0; x < sh.x; ++x) std::memcpy(fill + x * vs, &v, vs);
      });
      src = fill;
    }
    for (uint32_t z = 0; z < sh.z; ++z) {
      for (uint32_t y = 0; y < sh.y; ++y, src += stride) {
        copy_row(dst + ((uint64_t{o.z + z} * d.y + (o.y + y)) * d.x + o.x) * vs, src, row_bytes);
      }
    }
  };
  // One thread: the copy is bound by memory, not by the core, and rows of KeyBlocks decoded on
  // the other core would cross between the cores' caches. Measured on 2 cores: 18 % faster
  // decoding of a 128×96×24 series than with the thread pool, and no slower at 256×256×64.
  for (size_t b = 0; b < s.grid->block_count(); ++b) {
    if (!over || held[b] != s.content[b]) copy_block(b);
  }
  return v4d::ok_status();
}

size_t Reader::live_keyblocks() const {
  size_t n = 0;
  for (const LiveKeyBlock& k : state_->keyblocks) n += k.live;
  return n;
}

uint64_t Reader::live_bytes() const {
  uint64_t n = 0;
  for (const LiveKeyBlock& k : state_->keyblocks) n += k.voxels.size();
  return n;
}

v4d::Result<VerifyReport> verify(const std::filesystem::path& path, const ReaderOptions& options,
                                 const v4d::VerifyProgress& progress) {
  V4D_ASSIGN_OR_RETURN(auto reader, Reader::open(path, options));
  return v4d::verify_govs<VerifyReport>(*reader, progress);
}

v4d::Result<std::unique_ptr<v4d::VolumeSequence>> open_sequence(const std::filesystem::path& path,
                                                                const ReaderOptions& options) {
  V4D_ASSIGN_OR_RETURN(auto reader, Reader::open(path, options));
  return std::unique_ptr<v4d::VolumeSequence>(new v4d::SteppedSequence<Reader>(std::move(reader)));
}

}  // namespace mvd
