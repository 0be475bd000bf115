#include "engine/torch_runtime.h"

#include <torch/torch.h>

#include <mutex>

namespace stmc::engine {

void configure_torch_threads(int n_threads) {
  static std::once_flag interop_once;
  std::call_once(interop_once, [] {
    try {
      at::set_num_interop_threads(1);
    } catch (const c10::Error&) {
      // Already used: keep libtorch's value.
    }
  });
  if (n_threads >= 1) at::set_num_threads(n_threads);
}

int torch_threads() {
  return at::get_num_threads();
}


}  // namespace stmc::engine
