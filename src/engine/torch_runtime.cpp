#include "engine/torch_runtime.h"

#include <dlfcn.h>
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
  if (n_threads >= 1) {
    at::set_num_threads(n_threads);
    if (const auto set = blas_thread_setter()) set(n_threads);
  }
}

BlasThreadSetter blas_thread_setter() {
  // OpenBLAS's pthreads build (Debian's libopenblas0-pthread, which libtorch's GEMMs call) keeps
  // its own pool, one thread per core, which libtorch's thread count does not reach; its idle
  // workers spin in sched_yield. Looked up in the process, so a libtorch without OpenBLAS (MKL)
  // simply has none.
  static const BlasThreadSetter fn =
      reinterpret_cast<BlasThreadSetter>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  return fn;
}

int blas_threads() {
  using Getter = int (*)();
  static const Getter fn =
      reinterpret_cast<Getter>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return fn != nullptr ? fn() : 0;
}

}  // namespace stmc::engine
