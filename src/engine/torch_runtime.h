// Process-wide libtorch settings. On small VMs one intra-op thread often beats two with OpenMP
// spinning, so the thread count is always set explicitly (never left to libtorch's default).
#pragma once

namespace stmc::engine {

// n_threads >= 1 sets the intra-op threads; 0 keeps one per physical core (libtorch default).
// Inter-op parallelism is set to 1 once per process (libtorch allows that only before use).
void configure_torch_threads(int n_threads);
int torch_threads();

}  // namespace stmc::engine
