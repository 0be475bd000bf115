// glibc malloc settings for tensor work. Each denoising step allocates and frees the same few MB
// of tensors; with glibc's defaults every block over 128 KiB is a fresh mmap whose pages fault in
// on first touch, and the freed top of the heap is trimmed after every step. Page faults are
// expensive on small VMs: measured 2.1x on the full-size denoiser forward (docs/performance.md)
// and 5.7 s -> 0.5 s of sampler overhead on a golden STMC case.
#pragma once

namespace stmc::core {

// Serves blocks up to 32 MiB (glibc's maximum for M_MMAP_THRESHOLD on 64-bit; larger values are
// refused) from the heap and keeps up to 1 GiB of freed heap. Process-wide and idempotent; a
// no-op where mallopt is unavailable.
void tune_malloc();

}  // namespace stmc::core
