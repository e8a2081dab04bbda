// A progress bar on stderr for long work, shown only when stderr is a terminal.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <string>

namespace skel::tools {

class Progress {
 public:
  Progress(std::string what, long long total)
      : what_(std::move(what)), total_(total), enabled_(isatty(fileno(stderr)) != 0) {}
  ~Progress() { Done(); }

  void Update(long long done) {
    if (!enabled_ || total_ <= 0) return;
    const int percent = static_cast<int>(100 * done / total_);
    if (percent == last_percent_) return;
    last_percent_ = percent;
    const int width = 40;
    const int filled = percent * width / 100;
    std::fprintf(stderr, "\r%s [%.*s%*s] %3d%%", what_.c_str(), filled,
                 "########################################", width - filled, "", percent);
    std::fflush(stderr);
  }
  void Done() {
    if (enabled_ && last_percent_ >= 0) std::fputc('\n', stderr);
    enabled_ = false;
  }

 private:
  std::string what_;
  long long total_;
  bool enabled_;
  int last_percent_ = -1;
};

}  // namespace skel::tools
