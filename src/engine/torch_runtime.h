// Process-wide libtorch settings. On small VMs one intra-op thread often beats two with OpenMP
// spinning, so the thread count is always set explicitly (never left to libtorch's default).
#pragma once

namespace stmc::engine {

// n_threads >= 1 sets the intra-op threads, and the BLAS library's own threads (OpenBLAS) to the
// same count; 0 keeps one per physical core (libtorch default). Inter-op parallelism is set to 1
// once per process (libtorch allows that only before use).
void configure_torch_threads(int n_threads);

// openblas_set_num_threads of the process's BLAS, or null when it is not OpenBLAS.
using BlasThreadSetter = void (*)(int);
BlasThreadSetter blas_thread_setter();
// The BLAS library's thread count (OpenBLAS), 0 when unknown.
int blas_threads();

}  // namespace stmc::engine
