// A progress bar on stderr for the long offline commands (`tandem fit`, `tandem eval`, `tandem
// replay`), shown only once an operation has taken more than a second and only on a terminal (so
// --json output and logs stay clean).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace tandem::app {

class Progress {
 public:
  explicit Progress(std::string what) : what_(std::move(what)), t0_(std::chrono::steady_clock::now()) {}
  void operator()(std::size_t done, std::size_t total) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    if (total == 0 || s < 1.0 || !isatty(STDERR_FILENO)) return;
    const int width = 30, fill = static_cast<int>(width * static_cast<double>(done) / static_cast<double>(total));
    std::fprintf(stderr, "\r%s [%s%s] %zu/%zu", what_.c_str(), std::string(static_cast<std::size_t>(fill), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - fill), '.').c_str(), done, total);
    shown_ = true;
    if (done == total) std::fprintf(stderr, "\n");
  }
  ~Progress() {
    if (shown_) std::fflush(stderr);
  }

 private:
  std::string what_;
  std::chrono::steady_clock::time_point t0_;
  bool shown_ = false;
};

}  // namespace tandem::app
