#include "dllo/reader.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include "dllo/working_tree.h"
#include "format.h"
#include "v4d/gov_container.h"
#include "v4d/thread_pool.h"

namespace dllo {

using v4d::ErrorCode;
using v4d::Status;

namespace {

// Mean and variance of a voxel leaf's decoded voxels (the file stores them for homogeneous
// octants only).
void fill_statistics(Leaf& leaf, v4d::VoxelType type) {
  v4d::visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    const size_t n = leaf.voxels.size() / sizeof(T);
    if (n == 0) return;
    const T* v = reinterpret_cast<const T*>(leaf.voxels.data());
    // 8- and 16-bit voxels sum exactly in 64-bit integers (a voxel leaf has at most 2^30
    // voxels, spec/dllo.md, so the sum of squares stays below 2^62), in a loop the compiler
    // vectorizes rather than a chain of dependent floating-point adds. Sums in doubles are exact
    // too while below 2^53, so leaves of up to 128³ voxels get the same mean and variance as
    // they did; larger ones get the exact sums. f32, f64, i32 and u32 voxels sum in doubles
    // (a 32-bit voxel's square alone needs 64 bits).
    constexpr bool kIntegerSums = std::is_integral_v<T> && sizeof(T) <= 2;
    using Sum = std::conditional_t<!kIntegerSums, double, std::conditional_t<std::is_signed_v<T>, int64_t, uint64_t>>;
    Sum s = 0, s2 = 0;
    for (size_t i = 0; i < n; ++i) {
      const Sum x = v[i];
      s += x;
      s2 += x * x;
    }
    const double sum = static_cast<double>(s), sum2 = static_cast<double>(s2);
    leaf.mean = sum / static_cast<double>(n);
    leaf.variance = std::max(0.0, sum2 / static_cast<double>(n) - leaf.mean * leaf.mean);
  });
}

Status at(Status s, uint64_t offset, const char* field) {
  if (s.ok() || s.byte_offset() >= 0) return s;
  return Status(s.code() == ErrorCode::kInvalidArgument ? ErrorCode::kCorrupt : s.code(), s.message(),
                static_cast<int64_t>(offset), field);
}

}  // namespace

struct Reader::State {
  std::unique_ptr<v4d::ByteSource> source;
  ReaderOptions options;
  FileInfo info;
  std::optional<Forest> forest;
  std::optional<WorkingTree> tree;
  int64_t gov = -1;            // index into info.govs of the loaded GOV
  uint64_t record_offset = 0;  // of the next step record
  uint32_t next_step = 0;
  bool at_gov_start = false;   // the next record is the GOV's first
  bool have_step = false;
  StepFrame frame;
  // next() reads on into a GOV from the step before, which the tree holds: its key frame may
  // carry over the tree's leaves that it repeats (carry_over).
  bool reads_on = false;
  // Where each voxel leaf of the tree was decoded from, by Forest::order (entries of leaves since
  // removed may linger: a voxel leaf's entry is written with it).
  struct Payload {
    v4d::BlockCoding coding;
    uint64_t offset, size;
  };
  std::map<uint64_t, Payload> payloads;
  std::vector<uint8_t> old_payload;  // carry_over's
  void carry_over(const std::vector<format::OctantRecord>& records, std::vector<Leaf>& leaves, std::vector<uint8_t>& carried,
                  std::vector<OctantKey>& dropped);

  v4d::gov::Layout layout() const {
    return {info.header_size, info.file_size, info.step_count, info.gov_length, format::kStepRecordHeaderSize};
  }
  Status load_gov(size_t g);
  Status read_step();
  int64_t gov_of(uint32_t t) const {
    for (size_t g = 0; g < info.govs.size(); ++g) {
      if (t >= info.govs[g].first_step && t < info.govs[g].first_step + info.govs[g].step_count) {
        return static_cast<int64_t>(g);
      }
    }
    return -1;
  }
};

Status Reader::State::load_gov(size_t g) {
  gov = -1;
  have_step = false;
  const GovInfo& gi = info.govs[g];
  const v4d::gov::GovSpan span{gi.offset, gi.size, gi.first_step, gi.step_count, 0};
  V4D_ASSIGN_OR_RETURN(v4d::gov::GovHeader h, v4d::gov::read_gov_header(*source, span, layout(), format::kMagics));
  V4D_RETURN_ERROR_IF(uint64_t{h.item_count} * format::kMinOctantRecordSize > h.gov_size, ErrorCode::kCorrupt,
                      "octant_count exceeds what the GOV can hold", static_cast<int64_t>(gi.offset + 24),
                      "octant_count");
  info.govs[g].octant_count = h.item_count;
  gov = static_cast<int64_t>(g);
  record_offset = gi.offset + v4d::gov::kGovHeaderSize;
  next_step = gi.first_step;
  at_gov_start = true;
  return v4d::ok_status();
}

Status Reader::State::read_step() {
  const GovInfo& g = info.govs[static_cast<size_t>(gov)];
  const uint64_t end = g.offset + g.size;
  V4D_RETURN_ERROR_IF(end - record_offset < format::kStepRecordHeaderSize, ErrorCode::kCorrupt,
                      "the GOV ends before step " + std::to_string(next_step), static_cast<int64_t>(record_offset),
                      "gov_size");
  V4D_ASSIGN_OR_RETURN(auto head, v4d::read_range(*source, record_offset, format::kStepRecordHeaderSize));
  V4D_ASSIGN_OR_RETURN(format::StepRecordHeader s, format::parse_step_record_header(head, record_offset));
  V4D_RETURN_ERROR_IF(s.step != next_step, ErrorCode::kCorrupt,
                      "step record " + std::to_string(s.step) + " where step " + std::to_string(next_step) +
                          " belongs",
                      static_cast<int64_t>(record_offset), "step");
  const uint64_t body_at = record_offset + format::kStepRecordHeaderSize;
  V4D_RETURN_ERROR_IF(s.body_size > end - body_at, ErrorCode::kCorrupt, "step record runs past its GOV",
                      static_cast<int64_t>(record_offset + 12), "body_size");
  V4D_ASSIGN_OR_RETURN(auto body, v4d::read_range(*source, body_at, s.body_size, s.body_size));
  V4D_RETURN_ERROR_IF(format::step_record_crc(head, body) != s.crc, ErrorCode::kChecksumMismatch,
                      "step record CRC-32 does not match", static_cast<int64_t>(record_offset + 20),
                      "record_crc32");
  V4D_RETURN_ERROR_IF(at_gov_start && s.kind == StepKind::kDelta, ErrorCode::kCorrupt,
                      "a dLLO before any key frame in its GOV", static_cast<int64_t>(record_offset + 4), "step_kind");
  const v4d::VoxelType type = info.volume.type;
  const size_t vs = v4d::voxel_size(type);
  frame = StepFrame{};
  frame.step = s.step;
  frame.kind = s.kind;
  frame.record_bytes = format::kStepRecordHeaderSize + s.body_size;
  have_step = false;  // until the tree is consistent again

  if (s.kind == StepKind::kDense) {
    V4D_RETURN_ERROR_IF(s.body_size != info.volume.volume_bytes() || s.record_count != 0, ErrorCode::kCorrupt,
                        "a dense step must hold exactly one raw volume", static_cast<int64_t>(record_offset + 8),
                        "body_size");
    v4d::Volume volume(info.volume.dims, type);
    std::copy(body.begin(), body.end(), volume.bytes().begin());
    std::vector<Leaf> leaves = dense_llo(volume, *forest);
    for (Leaf& l : leaves) frame.changed.push_back(l.key);
    v4d::default_thread_pool().parallel_for(leaves.size(), [&](size_t i) { fill_statistics(leaves[i], type); });
    payloads.clear();
    V4D_RETURN_IF_ERROR(tree->reset(std::move(leaves)));
  } else {
    v4d::ByteReader r(body, body_at);
    std::vector<format::OctantRecord> records(s.record_count);
    std::vector<uint64_t> offsets(s.record_count);
    uint32_t previous_root = 0;
    for (uint32_t i = 0; i < s.record_count; ++i) {
      offsets[i] = r.offset();
      V4D_RETURN_IF_ERROR(format::read_octant_record(r, *forest, type, previous_root, records[i]));
    }
    V4D_RETURN_ERROR_IF(r.remaining() != 0, ErrorCode::kCorrupt, "bytes left after the step's octant records",
                        static_cast<int64_t>(r.offset()), "record_count");
    std::vector<Leaf> leaves(records.size());
    std::vector<Status> decoded(records.size());
    std::vector<uint8_t> carried(records.size(), 0);
    std::vector<OctantKey> dropped;
    const bool compare = s.kind == StepKind::kKeyFrame && reads_on;
    if (compare) carry_over(records, leaves, carried, dropped);
    // A key frame replaces the whole tree: its leaves take the memory of the tree's (if this step
    // fails, the tree is no step of the file either way: next() starts over at a key frame).
    if (s.kind == StepKind::kKeyFrame) tree->clear();
    for (size_t i = 0; i < records.size(); ++i) {
      if (records[i].kind == format::RecordKind::kVoxels && !carried[i]) {
        leaves[i].voxels = tree->take_buffer(forest->box(records[i].key).voxel_count() * vs);
      }
    }
    v4d::default_thread_pool().parallel_for(records.size(), [&](size_t i) {
      const format::OctantRecord& rec = records[i];
      Leaf& leaf = leaves[i];
      leaf.key = rec.key;
      if (rec.kind == format::RecordKind::kHomogeneous) {
        leaf.kind = LeafKind::kHomogeneous;
        leaf.value = rec.value;
        leaf.mean = rec.mean;
        leaf.variance = rec.variance;
      } else if (rec.kind == format::RecordKind::kVoxels) {
        leaf.kind = LeafKind::kVoxels;  // leaf.voxels is sized (take_buffer above), and written whole here
        if (carried[i]) return;         // or carried over with its statistics
        decoded[i] = v4d::decode_block(rec.coding, type, forest->box(rec.key).extent, rec.payload, leaf.voxels,
                                       rec.payload_offset);
        if (decoded[i].ok()) fill_statistics(leaf, type);
      }
    });
    for (const Status& st : decoded) V4D_RETURN_IF_ERROR(st);
    for (size_t i = 0; i < records.size(); ++i) {
      if (!carried[i]) frame.changed.push_back(records[i].key);
      frame.carried += carried[i];
    }
    frame.changed.insert(frame.changed.end(), dropped.begin(), dropped.end());
    frame.compared = compare;
    if (s.kind == StepKind::kKeyFrame) payloads.clear();
    for (const format::OctantRecord& rec : records) {
      if (rec.kind == format::RecordKind::kVoxels) {
        payloads[forest->order(rec.key)] = {rec.coding, rec.payload_offset, rec.payload.size()};
      }
    }
    if (s.kind == StepKind::kKeyFrame) {
      V4D_RETURN_ERROR_IF(std::any_of(records.begin(), records.end(),
                                      [](const auto& rec) { return rec.kind == format::RecordKind::kPseudoEmpty; }),
                          ErrorCode::kCorrupt, "a pseudo-empty node in a key frame", static_cast<int64_t>(body_at),
                          "octant_kind");
      V4D_RETURN_IF_ERROR(at(tree->reset(std::move(leaves)), body_at, "octant_key"));
    } else {
      for (size_t i = 0; i < records.size(); ++i) {
        Change c;
        c.key = records[i].key;
        c.pseudo_empty = records[i].kind == format::RecordKind::kPseudoEmpty;
        if (c.pseudo_empty) {
          V4D_RETURN_ERROR_IF(!tree->occupied(c.key), ErrorCode::kCorrupt, "a pseudo-empty node that removes nothing",
                              static_cast<int64_t>(offsets[i]), "octant_key");
          ++frame.pseudo_empty;
        } else {
          c.leaf = std::move(leaves[i]);
        }
        V4D_RETURN_IF_ERROR(at(tree->apply(std::move(c)), offsets[i], "octant_key"));
      }
    }
  }
  record_offset = body_at + s.body_size;
  next_step = s.step + 1;
  at_gov_start = false;
  have_step = true;
  frame.leaves = tree->leaves().size();
  return v4d::ok_status();
}

// Before a key frame read on to replaces the tree: marks (`carried`) its records that repeat the
// tree's leaf at the same key, of the same kind and value, or of the same coding and payload bytes
// (which decode to the same voxels), and gives those of voxels that leaf's voxels and statistics;
// lists the octants of the tree's leaves whose key no record has (`dropped`). The old payload is
// read again from the file, only where coding and size agree. On a coherent series most leaves
// of a key frame repeat the step before's, and reading on into a GOV then costs what a dLLO does.
void Reader::State::carry_over(const std::vector<format::OctantRecord>& records, std::vector<Leaf>& leaves,
                               std::vector<uint8_t>& carried, std::vector<OctantKey>& dropped) {
  const std::map<uint64_t, Leaf>& old = tree->leaves();
  std::vector<std::pair<uint64_t, size_t>> named(records.size());
  for (size_t i = 0; i < records.size(); ++i) named[i] = {forest->order(records[i].key), i};
  std::sort(named.begin(), named.end());
  for (const auto& [order, leaf] : old) {
    auto it = std::lower_bound(named.begin(), named.end(), std::pair<uint64_t, size_t>{order, 0});
    bool kept = false;
    for (; it != named.end() && it->first == order && !kept; ++it) kept = records[it->second].key == leaf.key;
    if (!kept) dropped.push_back(leaf.key);
  }
  const size_t vs = v4d::voxel_size(info.volume.type);
  for (const auto& [order, i] : named) {
    const format::OctantRecord& rec = records[i];
    auto it = old.find(order);
    if (it == old.end() || !(it->second.key == rec.key)) continue;
    const Leaf& was = it->second;
    if (rec.kind == format::RecordKind::kHomogeneous) {
      carried[i] = was.kind == LeafKind::kHomogeneous && std::memcmp(&was.value, &rec.value, sizeof rec.value) == 0;
      continue;
    }
    if (rec.kind != format::RecordKind::kVoxels || was.kind != LeafKind::kVoxels) continue;
    auto from = payloads.find(order);
    if (from == payloads.end() || from->second.coding != rec.coding || from->second.size != rec.payload.size()) continue;
    if (!v4d::holds_bytes_at(*source, from->second.offset, rec.payload, old_payload)) continue;
    if (was.voxels.size() != forest->box(rec.key).voxel_count() * vs) continue;  // a repeated record took them
    leaves[i].mean = was.mean, leaves[i].variance = was.variance;
    leaves[i].voxels = tree->take_voxels(rec.key);
    carried[i] = 1;
  }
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
  FileInfo& info = st->info;
  info.volume = h.info;
  info.step_count = h.step_count;
  info.error_mode = h.error_mode;
  info.error_bound = h.error_bound;
  info.root_level = h.root_level;
  info.min_leaf_level = h.min_leaf_level;
  info.gov_length = h.gov_length;
  info.background = h.background;
  info.variance_threshold = h.variance_threshold;
  info.version_minor = static_cast<uint16_t>(header_bytes[10] | (header_bytes[11] << 8));
  info.header_size = header_size;
  const uint64_t limit = v4d::effective_max_volume_bytes({options.max_volume_bytes, false});
  V4D_RETURN_ERROR_IF(h.info.volume_bytes() > limit, ErrorCode::kLimitExceeded,
                      "one volume needs " + std::to_string(h.info.volume_bytes()) + " bytes, above the limit of " +
                          std::to_string(limit),
                      16, "dims");
  auto forest = Forest::make(h.info.dims, h.root_level, h.min_leaf_level);
  V4D_RETURN_ERROR_IF(!forest.ok(), ErrorCode::kCorrupt, "the header's tree is invalid: " + forest.status().message(),
                      34, "root_level");
  // The working tree holds up to one leaf per position of the deepest level (a Leaf in a map
  // node, about 150 bytes with its allocations): a tree of tiny leaves over a large volume could
  // need far more memory than its voxels, so the positions are capped by the same limit.
  constexpr uint64_t kBytesPerLeaf = 160;
  const uint64_t edge = uint64_t{1} << h.min_leaf_level;
  const uint64_t positions = ((h.info.dims.x + edge - 1) / edge) * ((h.info.dims.y + edge - 1) / edge) *
                             ((h.info.dims.z + edge - 1) / edge);
  V4D_RETURN_ERROR_IF(positions > limit / kBytesPerLeaf, ErrorCode::kLimitExceeded,
                      "a tree of " + std::to_string(positions) + " leaf positions (leaves from " +
                          std::to_string(edge) + " voxels) needs more memory than the limit of " +
                          std::to_string(limit) + " bytes allows",
                      35, "min_leaf_level");
  st->forest.emplace(*forest);
  st->tree.emplace(*st->forest, h.info.type, h.background);
  V4D_ASSIGN_OR_RETURN(auto found, v4d::gov::find_govs(*st->source, st->layout(), format::kMagics, options.strict));
  info.index_rebuilt = found.index_rebuilt;
  for (const auto& g : found.govs) info.govs.push_back({g.offset, g.size, g.first_step, g.step_count, g.item_count});
  return std::unique_ptr<Reader>(new Reader(std::move(st)));
}

const FileInfo& Reader::info() const { return state_->info; }
const Forest& Reader::forest() const { return *state_->forest; }
const std::map<uint64_t, Leaf>& Reader::leaves() const { return state_->tree->leaves(); }

Status Reader::seek(uint32_t t) {
  State& s = *state_;
  V4D_RETURN_ERROR_IF(t >= s.info.step_count, ErrorCode::kNotFound,
                      "step " + std::to_string(t) + " of " + std::to_string(s.info.step_count));
  const int64_t g = s.gov_of(t);
  V4D_RETURN_ERROR_IF(g < 0, ErrorCode::kNotFound, "step " + std::to_string(t) + " is in a GOV the file lost");
  // Continue in the loaded GOV when t lies ahead; else start over at its key frame.
  if (!(s.gov == g && s.next_step <= t)) V4D_RETURN_IF_ERROR(s.load_gov(static_cast<size_t>(g)));
  while (s.next_step < t) {
    Status st = s.read_step();
    if (!st.ok()) {
      s.gov = -1;
      return st;
    }
  }
  return v4d::ok_status();
}

v4d::Result<const StepFrame*> Reader::next() {
  State& s = *state_;
  V4D_RETURN_ERROR_IF(s.next_step >= s.info.step_count, ErrorCode::kNotFound, "no steps left");
  const bool in_gov = s.gov >= 0 && s.next_step < s.info.govs[static_cast<size_t>(s.gov)].first_step +
                                                      s.info.govs[static_cast<size_t>(s.gov)].step_count;
  // Reading on from the step the tree holds, into the next GOV's key frame (carry_over).
  const bool reads_on = !in_gov && s.have_step;
  if (!in_gov) V4D_RETURN_IF_ERROR(seek(s.next_step));
  s.reads_on = reads_on && s.at_gov_start;
  Status st = s.read_step();
  s.reads_on = false;
  if (!st.ok()) {
    s.gov = -1;  // the tree is no longer a step of the file
    return st;
  }
  return &s.frame;
}

Status Reader::reconstruct(v4d::Volume& out) const {
  V4D_RETURN_ERROR_IF(!state_->have_step, ErrorCode::kInvalidArgument, "no step decoded yet");
  return state_->tree->reconstruct(out);
}

Status Reader::reconstruct_over(v4d::Volume& out, std::span<const OctantKey> changed) const {
  V4D_RETURN_ERROR_IF(!state_->have_step, ErrorCode::kInvalidArgument, "no step decoded yet");
  const WorkingTree& tree = *state_->tree;
  bool over = out.dims() == tree.forest().dims() && out.type() == tree.type();
  for (size_t i = 0; i < changed.size() && over; ++i) over = tree.forest().contains(changed[i]);
  if (!over) return tree.reconstruct(out);
  tree.reconstruct_over(out, changed);
  return v4d::ok_status();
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

}  // namespace dllo
