// What the CPU offers the model's reduced-precision path (GenerateOptions::precision): bf16
// GEMMs run fast only where the CPU has bf16 dot-product instructions (AVX512-BF16, or AMX with
// bf16 tiles); elsewhere libtorch's bf16 matmul emulates them and is slower than fp32.
#pragma once

#include <string>

namespace stmc::core {

// True when the CPU has AVX512-BF16 (cpuid leaf 7.1 EAX bit 5) or AMX-BF16 (leaf 7.0 EDX bit 22)
// and the OS saves the AVX-512 state (XCR0 bits 5-7). The environment variable STMC_NO_BF16=1
// makes it false (tests of the refusal on a CPU that has bf16). Torch-free.
bool cpu_has_bf16();

// The CPU's bf16 instructions as one phrase ("AVX512-BF16", "AVX512-BF16 and AMX-BF16", "none").
std::string cpu_bf16_features();

}  // namespace stmc::core
