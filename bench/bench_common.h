// What both benchmarks share: timing, the sgemm reference rate and the environment warning.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/cpu_features.h"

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

// --precision's comma-separated list ("fp32,bf16", modified by strtok) into `out`; false, with
// the message on stderr, for an unknown name or bf16 on a CPU without it. "fp32-torch" is fp32
// on the torch path (model::set_fast_path(false)); "fp32" takes the fast path where it is on.
inline bool parse_precisions(char* list, std::vector<std::string>* out) {
  out->clear();
  for (char* s = std::strtok(list, ","); s; s = std::strtok(nullptr, ",")) {
    if (std::strcmp(s, "fp32") && std::strcmp(s, "bf16") && std::strcmp(s, "fp32-torch")) {
      std::fprintf(stderr,
                   "error: --precision: unknown precision '%s' (fp32, fp32-torch or bf16)\n", s);
      return false;
    }
    if (!std::strcmp(s, "bf16") && !stmc::core::cpu_has_bf16()) {
      std::fprintf(stderr, "error: --precision: bf16 needs a CPU with AVX512-BF16 or AMX\n");
      return false;
    }
    out->push_back(s);
  }
  return true;
}

}  // namespace stmc::bench
