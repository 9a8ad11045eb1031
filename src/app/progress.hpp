// SPDX-License-Identifier: MIT
// The progress bar of the frame loops (crowd, scene): on stderr, and only when it is a terminal.
#pragma once

#include <cstdint>
#include <cstdio>
#include <unistd.h>

namespace vkskin::app {

class Progress {
 public:
  explicit Progress(uint32_t total) : total_(total), enabled_(isatty(STDERR_FILENO) != 0) {}
  void update(uint32_t done) {
    if (!enabled_) return;
    const int width = 40;
    const int filled = int(double(done) / total_ * width);
    std::fprintf(stderr, "\r[%.*s%*s] %u/%u frames", filled, "########################################",
                 width - filled, "", done, total_);
    if (done == total_) std::fprintf(stderr, "\r%*s\r", width + 30, "");
    std::fflush(stderr);
  }

 private:
  uint32_t total_;
  bool enabled_;
};

}  // namespace vkskin::app
