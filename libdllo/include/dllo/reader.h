// DLLO decoder: opens a file or byte source, seeks to any step (reading at most one GOV), and
// streams steps, keeping one working octree. Every size, count, key and offset read from the file
// is validated before use; errors name the field and its byte offset. A file whose index is
// missing or damaged still yields its intact GOVs (found by scanning), unless strict.
#ifndef DLLO_READER_H_
#define DLLO_READER_H_

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "dllo/forest.h"
#include "dllo/llo.h"
#include "dllo/types.h"
#include "v4d/byte_source.h"
#include "v4d/status.h"
#include "v4d/stepped_reader.h"
#include "v4d/volume.h"
#include "v4d/volume_sequence.h"

namespace dllo {

struct ReaderOptions {
  // 0: v4d's default limit. Also caps the working tree: files whose deepest level has more than
  // max_volume_bytes / 160 leaf positions are refused (kLimitExceeded).
  uint64_t max_volume_bytes = 0;
  bool strict = false;            // a damaged footer or index is an error instead of a scan
};

struct GovInfo {
  uint64_t offset = 0, size = 0;
  uint32_t first_step = 0, step_count = 0;
  uint32_t octant_count = 0;  // octant records in the GOV (from its header)
};

struct FileInfo {
  v4d::VolumeInfo volume;
  uint32_t step_count = 0;
  ErrorMode error_mode = ErrorMode::kLossless;
  double error_bound = 0;
  uint8_t root_level = 0, min_leaf_level = 0;
  uint32_t gov_length = 0;
  double background = 0;
  double variance_threshold = 0;
  uint16_t version_minor = 0;
  uint64_t file_size = 0, header_size = 0;
  std::vector<GovInfo> govs;
  bool index_rebuilt = false;
};

enum class StepKind : uint8_t { kKeyFrame = 0, kDelta = 1, kDense = 2 };

// What one step changed. After a key frame or a dense step every octant counts as changed.
struct StepFrame {
  uint32_t step = 0;
  StepKind kind = StepKind::kKeyFrame;
  uint64_t record_bytes = 0;          // bytes of the step record
  std::vector<OctantKey> changed;     // octants replaced or (pseudo-empty) removed, in record order
  uint32_t pseudo_empty = 0;          // of those, removed
  // A key frame that the reader read on to from the step before (next() across a GOV boundary):
  // its leaves that repeat that step's leaf at the same key (the same kind and value, or coding
  // and payload bytes) kept that leaf's decoded voxels (`carried` of them), and `changed` lists
  // only where it differs from that step, as a dLLO's does: its other leaves, and the octants of
  // that step's leaves it does not have.
  bool compared = false;
  uint32_t carried = 0;
  uint64_t leaves = 0;  // the working tree's leaves after this step
};

class Reader {
 public:
  static v4d::Result<std::unique_ptr<Reader>> open(const std::filesystem::path& path, const ReaderOptions& options = {});
  static v4d::Result<std::unique_ptr<Reader>> open(std::unique_ptr<v4d::ByteSource> source,
                                                   const ReaderOptions& options = {});
  ~Reader();

  const FileInfo& info() const;
  const Forest& forest() const;
  // Positions before step t: the next next() returns t. Decodes from t's GOV's key frame.
  v4d::Status seek(uint32_t t);
  // Decodes the next step into the working tree.
  v4d::Result<const StepFrame*> next();
  // The working tree's leaves (the step last returned by next()), by forest order.
  const std::map<uint64_t, Leaf>& leaves() const;
  // The dense volume of that step.
  v4d::Status reconstruct(v4d::Volume& out) const;
  // The same, where `out` holds the volume of an earlier step of the same key frame's chain and
  // `changed` names every octant replaced or removed since (the StepFrame::changed of each step
  // after it, up to this one): only those octants are rewritten, and the result is byte for byte
  // reconstruct()'s. A streaming renderer that keeps two volumes rewrites a few octants per step
  // instead of the whole volume. Where `out` is not of the file's dims and type, or a key is not
  // in the forest, it is reconstruct().
  v4d::Status reconstruct_over(v4d::Volume& out, std::span<const OctantKey> changed) const;

 private:
  struct State;
  explicit Reader(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// The outcome of decoding each GOV end to end (v4d/stepped_reader.h).
using GovCheck = v4d::GovCheckOf<GovInfo>;
using VerifyReport = v4d::VerifyReportOf<FileInfo, GovInfo>;
// Decodes every GOV; reports which are intact.
v4d::Result<VerifyReport> verify(const std::filesystem::path& path, const ReaderOptions& options = {},
                                 const v4d::VerifyProgress& progress = {});

// The file as a VolumeSequence (random access through seek).
v4d::Result<std::unique_ptr<v4d::VolumeSequence>> open_sequence(const std::filesystem::path& path,
                                                                const ReaderOptions& options = {});

}  // namespace dllo

#endif  // DLLO_READER_H_
