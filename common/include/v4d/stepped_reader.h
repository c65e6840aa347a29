// What MVD's and DLLO's readers share above their formats: a reader of a GOV container that
// seeks to a step, decodes the next one and reconstructs it (seek(t), next(), reconstruct(out),
// info().govs / step_count / volume) gives a checker of every GOV and a VolumeSequence.
#ifndef V4D_STEPPED_READER_H_
#define V4D_STEPPED_READER_H_

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include "v4d/byte_source.h"
#include "v4d/status.h"
#include "v4d/volume.h"
#include "v4d/volume_sequence.h"

namespace v4d {

// Reader::open(path): the file as a byte source, errors prefixed with its name.
template <class Reader, class Options>
Result<std::unique_ptr<Reader>> open_path(const std::filesystem::path& path, const Options& options) {
  V4D_ASSIGN_OR_RETURN(auto source, open_file_source(path));
  auto reader = Reader::open(std::move(source), options);
  if (!reader.ok()) return reader.status().with_context("'" + path.string() + "'");
  return reader;
}

// The outcome of decoding one GOV end to end.
template <class GovInfo>
struct GovCheckOf {
  GovInfo gov;
  Status status;
};

template <class FileInfo, class GovInfo>
struct VerifyReportOf {
  FileInfo info;
  std::vector<GovCheckOf<GovInfo>> govs;
  uint32_t intact_steps = 0;  // steps that decoded
  // Every declared step decoded and nothing was damaged (the index included).
  bool ok() const {
    if (info.index_rebuilt || intact_steps != info.step_count) return false;
    return std::all_of(govs.begin(), govs.end(), [](const auto& g) { return g.status.ok(); });
  }
};

// After each GOV checked: GOVs done, GOVs found (a progress bar's feed).
using VerifyProgress = std::function<void(uint32_t done, uint32_t total)>;

// Decodes every GOV the reader found; damage in one GOV does not stop the others.
template <class Report, class Reader>
Report verify_govs(Reader& reader, const VerifyProgress& progress = {}) {
  Report report;
  report.info = reader.info();
  Volume volume;
  for (const auto& g : report.info.govs) {
    typename decltype(report.govs)::value_type check{g, reader.seek(g.first_step)};
    for (uint32_t t = 0; t < g.step_count && check.status.ok(); ++t) {
      auto frame = reader.next();
      check.status = frame.ok() ? reader.reconstruct(volume) : frame.status();
    }
    if (check.status.ok()) report.intact_steps += g.step_count;
    report.govs.push_back(check);
    if (progress) progress(static_cast<uint32_t>(report.govs.size()), static_cast<uint32_t>(report.info.govs.size()));
  }
  report.info = reader.info();  // the reader learns counts from GOV headers as it reads them
  return report;
}

// A stepped reader as a VolumeSequence: sequential reads stream, others seek.
template <class Reader>
class SteppedSequence final : public VolumeSequence {
 public:
  explicit SteppedSequence(std::unique_ptr<Reader> reader) : reader_(std::move(reader)) {}
  const VolumeInfo& info() const override { return reader_->info().volume; }
  uint32_t step_count() const override { return reader_->info().step_count; }
  Status read_step(uint32_t t, Volume& out) override {
    if (t != next_) V4D_RETURN_IF_ERROR(reader_->seek(t));
    next_ = UINT32_MAX;  // unknown until this read completes
    auto frame = reader_->next();
    if (!frame.ok()) return frame.status();
    V4D_RETURN_IF_ERROR(reader_->reconstruct(out));
    next_ = t + 1;
    return ok_status();
  }

 private:
  std::unique_ptr<Reader> reader_;
  uint32_t next_ = 0;
};

}  // namespace v4d

#endif  // V4D_STEPPED_READER_H_
