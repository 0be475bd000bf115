#include "core/cpu_features.h"

#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

namespace stmc::core {

namespace {

struct Bf16Features {
  bool avx512_bf16 = false;
  bool amx_bf16 = false;
};

Bf16Features detect() {
  Bf16Features f;
#if defined(__x86_64__) || defined(__i386__)
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return f;
  const bool osxsave = (ecx >> 27) & 1u;
  if (!osxsave) return f;
  unsigned xcr0_lo = 0, xcr0_hi = 0;
  __asm__ volatile("xgetbv" : "=a"(xcr0_lo), "=d"(xcr0_hi) : "c"(0));
  const bool avx512_state = (xcr0_lo & 0xE6u) == 0xE6u;  // SSE, AVX, opmask, ZMM0-15, ZMM16-31
  const bool amx_state = (xcr0_lo & (3u << 17)) == (3u << 17);  // XTILECFG, XTILEDATA
  if (__get_cpuid_max(0, nullptr) < 7) return f;
  __cpuid_count(7, 0, eax, ebx, ecx, edx);
  const unsigned max_sub = eax;
  f.amx_bf16 = amx_state && ((edx >> 22) & 1u);
  if (max_sub >= 1) {
    __cpuid_count(7, 1, eax, ebx, ecx, edx);
    f.avx512_bf16 = avx512_state && ((eax >> 5) & 1u);
  }
#endif
  return f;
}

const Bf16Features& features() {
  static const Bf16Features f = detect();
  return f;
}

}  // namespace

bool cpu_has_bf16() {
  const char* off = std::getenv("STMC_NO_BF16");
  if (off != nullptr && std::strcmp(off, "") != 0 && std::strcmp(off, "0") != 0) return false;
  return features().avx512_bf16 || features().amx_bf16;
}

std::string cpu_bf16_features() {
  const Bf16Features& f = features();
  if (f.avx512_bf16 && f.amx_bf16) return "AVX512-BF16 and AMX-BF16";
  if (f.avx512_bf16) return "AVX512-BF16";
  if (f.amx_bf16) return "AMX-BF16";
  return "none";
}

}  // namespace stmc::core
