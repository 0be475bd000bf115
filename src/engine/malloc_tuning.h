// glibc malloc settings for the sampling loop. Each denoising step allocates and frees the same
// few MB of tensors; with glibc's defaults the freed top of the heap is trimmed (and large
// blocks unmapped) after every step, so the next step page-faults it all back in. Measured on
// a golden STMC case (denoiser a, 100 steps): 5.7 s of sampler overhead with the defaults,
// 0.5 s with these settings. Process-wide, like the torch thread settings; idempotent.
#pragma once

namespace stmc::engine {

// Keeps up to 256 MiB of freed heap and serves blocks below 64 MiB from the heap (no-op where
// mallopt is unavailable).
void tune_malloc_for_inference();

}  // namespace stmc::engine
