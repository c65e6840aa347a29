// A one-line progress bar on stderr, drawn only on a terminal (and never with --quiet).
#ifndef V4D_TOOLS_PROGRESS_BAR_H_
#define V4D_TOOLS_PROGRESS_BAR_H_

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "v4d/volume_sequence.h"

namespace v4d::cli {

class ProgressBar {
 public:
  explicit ProgressBar(const char* label, bool wanted = true) : label_(label), enabled_(wanted && ::isatty(2) != 0) {}
  void update(uint32_t done, uint32_t total) {
    if (!enabled_ || total == 0) return;
    const int width = 30, filled = static_cast<int>(int64_t{width} * done / total);
    std::fprintf(stderr, "\r%s [%s%s] %u/%u", label_, std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total);
    if (done == total) std::fprintf(stderr, "\r%*s\r", width + 40, "");
  }

 private:
  const char* label_;
  bool enabled_;
};

// A sequence that moves a bar as its steps are read (decode, convert).
class ProgressSequence final : public VolumeSequence {
 public:
  ProgressSequence(VolumeSequence& inner, ProgressBar& bar) : inner_(inner), bar_(bar) {}
  const VolumeInfo& info() const override { return inner_.info(); }
  uint32_t step_count() const override { return inner_.step_count(); }
  Status read_step(uint32_t t, Volume& out) override {
    Status status = inner_.read_step(t, out);
    bar_.update(t + 1, inner_.step_count());
    return status;
  }

 private:
  VolumeSequence& inner_;
  ProgressBar& bar_;
};

}  // namespace v4d::cli

#endif  // V4D_TOOLS_PROGRESS_BAR_H_
