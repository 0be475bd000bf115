// "step 37/100 [=========>      ] 12.3 it/s ETA 5.1 s", redrawn in place on stderr; shared by
// the commands that run the sampler.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace stmc::app {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label = "step") : label_(std::move(label)) {}
  void update(int step, int total) {
    const double el = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = el > 0 ? step / el : 0;
    const double eta = rate > 0 ? (total - step) / rate : 0;
    const int width = 30, fill = total > 0 ? width * step / total : width;
    std::string bar(static_cast<size_t>(fill), '=');
    bar.resize(width, ' ');
    std::fprintf(stderr, "\r%s %d/%d [%s] %.1f it/s ETA %.1f s ", label_.c_str(), step, total,
                 bar.c_str(), rate, eta);
    if (step == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  Clock::time_point start_ = Clock::now();
};

}  // namespace stmc::app
