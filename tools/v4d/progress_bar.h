// A one-line progress bar on stderr, drawn only on a terminal.
#ifndef V4D_TOOLS_PROGRESS_BAR_H_
#define V4D_TOOLS_PROGRESS_BAR_H_

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace v4d::cli {

class ProgressBar {
 public:
  explicit ProgressBar(const char* label) : label_(label), enabled_(::isatty(2) != 0) {}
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

}  // namespace v4d::cli

#endif  // V4D_TOOLS_PROGRESS_BAR_H_
