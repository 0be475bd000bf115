// What both benchmarks share: timing, the sgemm reference rate and the environment warning.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <torch/torch.h>

namespace stmc::bench {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Median wall time of `reps` calls (after one warm-up).
template <typename F>
double median_time(int reps, F&& f) {
  f();
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = Clock::now();
    f();
    t.push_back(seconds_since(t0));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// GFLOP/s of torch::mm on [m, k] x [k, n] with the current thread setting: the denominator of
// every "% of sgemm" the benchmarks print.
inline double sgemm_gflops(int64_t m, int64_t k, int64_t n, int reps) {
  torch::manual_seed(0);
  const torch::Tensor a = torch::randn({m, k}), b = torch::randn({k, n});
  torch::Tensor c = torch::empty({m, n});
  const double t = median_time(reps, [&] { torch::mm_out(c, a, b); });
  return 2.0 * m * k * n / t / 1e9;
}

// This sandbox exports OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE, which change OpenBLAS's kernels.
inline void warn_if_openblas_env() {
  if (std::getenv("OPENBLAS_CORETYPE") || std::getenv("OPENBLAS_L2_SIZE"))
    std::fprintf(stderr,
                 "warning: OPENBLAS_CORETYPE/OPENBLAS_L2_SIZE are set; unset them for "
                 "representative numbers\n");
}

}  // namespace stmc::bench
