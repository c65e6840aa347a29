// The MVD decoder: a seekable streaming reader (spec/mvd.md).
//
// Usage:
//   auto reader = mvd::Reader::open("scan.mvd");
//   if (!reader.ok()) ...;
//   v4d::Volume volume;
//   while (true) {
//     auto frame = (*reader)->next();          // kNotFound after the last step
//     if (!frame.ok()) break;
//     (*reader)->reconstruct(volume);          // or walk (*frame)->table with keyblock()
//   }
//
// Memory: the reader holds one GOV's live KeyBlocks (each released after its last volume
// number) and one block table; seek(t) reads at most the GOV that holds t. Every count, size,
// offset and index read from the file is validated before use; errors name the field and the
// absolute byte offset.
#ifndef MVD_READER_H_
#define MVD_READER_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include "mvd/types.h"
#include "v4d/byte_source.h"
#include "v4d/status.h"
#include "v4d/stepped_reader.h"
#include "v4d/volume.h"
#include "v4d/volume_sequence.h"

namespace mvd {

inline constexpr uint32_t kEmptyBlock = 0xFFFFFFFF;  // table entry of an all-zero block
inline constexpr uint64_t kEmptyContent = UINT64_MAX;  // StepFrame::content of an empty location

struct ReaderOptions {
  // Largest volume the reader will reconstruct, in bytes (0 = a quarter of physical memory).
  uint64_t max_volume_bytes = 0;
  // true: a missing or damaged footer / GOV index is an error. false (default): the GOVs are
  // found by scanning their headers, so a truncated or damaged file still yields every intact GOV.
  bool strict = false;
};

struct GovInfo {
  uint64_t offset = 0;  // of its header in the file
  uint64_t size = 0;    // bytes, header included
  uint32_t first_step = 0;
  uint32_t step_count = 0;
  uint32_t keyblock_count = 0;
};

struct FileInfo {
  v4d::VolumeInfo volume;
  uint32_t step_count = 0;  // declared by the header; GOVs lost to damage leave steps missing
  ErrorMode error_mode = ErrorMode::kLossless;
  double error_bound = 0;
  v4d::Dims block;
  uint32_t gov_length = 0;
  uint16_t version_minor = 0;
  uint64_t file_size = 0;
  uint64_t header_size = 0;
  std::vector<GovInfo> govs;   // the GOVs found, in step order
  bool index_rebuilt = false;  // the footer or index was unusable: GOVs were found by scanning
};

enum class KeyBlockKind : uint8_t { kHomogeneous = 1, kVoxels = 2 };

// A live KeyBlock of the current GOV. Views stay valid until the next call to next() or seek().
struct KeyBlockView {
  KeyBlockKind kind = KeyBlockKind::kVoxels;
  v4d::Dims shape;
  double value = 0;                     // kHomogeneous: every voxel's value
  std::span<const uint8_t> voxels;      // kVoxels: shape.voxel_count() voxels, x fastest
  uint32_t first_use = 0;               // step
  uint32_t last_volume_number = 0;      // step after which it is released
};

// One decoded step, at block level. Valid until the next call to next() or seek().
struct StepFrame {
  uint32_t step = 0;
  uint32_t gov = 0;  // index into FileInfo::govs; KeyBlock indices are per GOV
  // Per block location (x fastest over the block grid): a KeyBlock index, or kEmptyBlock.
  std::span<const uint32_t> table;
  // Per location: which voxels it holds, as an id that is the same wherever the voxels are, in
  // every step that any reader of this file returns: the GOV (its first step, high 32 bits) and
  // index of the KeyBlock whose payload was decoded for them. Within a GOV, that is the KeyBlock
  // itself. A KeyBlock of a GOV's first step that repeats the KeyBlock its location held the step
  // before (the same kind, shape and value, or coding and payload bytes) is not decoded again
  // when the reader reads on from that step: it takes that KeyBlock's voxels and id (`carried`).
  // Different ids may still hold the same voxels. kEmptyContent where the location is empty.
  std::span<const uint64_t> content;
  // Per location: 1 if its content may differ from the previous step returned (another content
  // id, or no previous step), 0 if it is certainly the same.
  std::span<const uint8_t> changed;
  uint64_t record_size = 0;        // bytes of this step's record in the file
  uint32_t new_homogeneous = 0;    // KeyBlocks first used at this step, by kind
  uint32_t new_voxels = 0;
  uint32_t carried = 0;            // of those, how many carried the GOV before's voxels over
};

class Reader {
 public:
  static v4d::Result<std::unique_ptr<Reader>> open(const std::filesystem::path& path,
                                                   const ReaderOptions& options = {});
  // Takes ownership of `source`.
  static v4d::Result<std::unique_ptr<Reader>> open(std::unique_ptr<v4d::ByteSource> source,
                                                   const ReaderOptions& options = {});
  ~Reader();

  const FileInfo& info() const;
  uint64_t block_count() const;
  v4d::Dims block_origin(uint64_t location) const;
  v4d::Dims block_shape(uint64_t location) const;

  // The next call to next() returns step t (kNotFound if t is past the end or in a GOV lost to
  // damage). Reads at most the GOV that holds t.
  v4d::Status seek(uint32_t t);
  // Decodes the next step (step 0 first). kNotFound after the last one.
  v4d::Result<const StepFrame*> next();
  // A KeyBlock of the current step's GOV (index from the frame's table).
  v4d::Result<KeyBlockView> keyblock(uint32_t index) const;
  // The dense volume of the step last returned by next().
  v4d::Status reconstruct(v4d::Volume& out) const;
  // The same, where `out` already holds the volume of an earlier step of this file whose content
  // was `held` (that step's StepFrame::content, copied; from this reader or another of the same
  // file): only the locations whose content differs are written, and the result is byte for byte
  // reconstruct()'s. A streaming renderer that keeps two volumes (decoding one while it renders
  // the other) rewrites a few blocks per step instead of the whole volume. Where `out` is not of
  // this file's dims and type, or `held` is not one entry per location, it is reconstruct().
  v4d::Status reconstruct_over(v4d::Volume& out, std::span<const uint64_t> held) const;

  size_t live_keyblocks() const;  // KeyBlocks held now
  uint64_t live_bytes() const;    // bytes of their voxels

 private:
  struct State;
  explicit Reader(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// The outcome of decoding each GOV end to end (v4d/stepped_reader.h).
using GovCheck = v4d::GovCheckOf<GovInfo>;
using VerifyReport = v4d::VerifyReportOf<FileInfo, GovInfo>;
// Decodes every GOV of the file; damage in one GOV does not stop the others.
v4d::Result<VerifyReport> verify(const std::filesystem::path& path, const ReaderOptions& options = {},
                                 const v4d::VerifyProgress& progress = {});

// The decoded file as a VolumeSequence (for tools: decode to NIfTI, metrics).
v4d::Result<std::unique_ptr<v4d::VolumeSequence>> open_sequence(const std::filesystem::path& path,
                                                                const ReaderOptions& options = {});

}  // namespace mvd

#endif  // MVD_READER_H_
