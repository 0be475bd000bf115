// Shared by the libFuzzer harnesses (docs/reliability.md, "Fuzzing"): the input as a string,
// and the rule every harness checks: a reader either returns or throws stmc::Error. Any other
// exception escapes and aborts the run (libFuzzer reports it as a crash), as do sanitizer
// reports.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "stmc/error.h"

namespace stmc::fuzz {

inline std::string input(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs f; stmc::Error (a rejected input) is the expected way to fail.
template <typename F>
void expect_clean(F&& f) {
  try {
    f();
  } catch (const Error&) {
  }
}

}  // namespace stmc::fuzz
