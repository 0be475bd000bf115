// Process-wide libtorch settings. On small VMs one intra-op thread often beats two with OpenMP
// spinning, so the thread count is always set explicitly (never left to libtorch's default).
#pragma once

namespace stmc::engine {

// n_threads >= 1 sets the intra-op threads; 0 keeps one per physical core (libtorch default).
// Inter-op parallelism is set to 1 once per process (libtorch allows that only before use).
void configure_torch_threads(int n_threads);
int torch_threads();

// Keeps freed tensor memory in the process heap (glibc mallopt: mmap threshold 32 MiB, no heap
// trimming below 1 GiB). By default every tensor over 128 KiB is a fresh mmap whose pages fault
// in on first touch; on VMs that fault path halved the denoiser's speed (docs/performance.md).
// Process-wide, so programs call it once at start; a no-op off glibc.
void configure_allocator();

}  // namespace stmc::engine
