// Shared helpers for the tests: where the golden files and the stmc binary are.
#pragma once

#include <functional>
#include <string>

#include "stmc/error.h"

namespace stmc::test {

// $STMC_GOLDEN_DIR, else ../shared/golden beside the checkout.
std::string golden_dir();
// golden_dir() + "/" + rel.
std::string golden_path(const std::string& rel);
// The built `stmc` command (for CLI tests); "" in the sanitizer build's stmc_reader_tests, which
// builds no stmc binary (STMC_SKIP_WITHOUT_STMC_BINARY skips the CLI part of a test there).
std::string stmc_binary();
// The source tree root.
std::string source_dir();
// A fresh empty temporary folder for this test (removed at process exit is not guaranteed).
std::string temp_dir(const std::string& name);
// Runs `stmc ARGS` (output discarded); its exit status, -1 if it did not exit normally.
int run_stmc(const std::string& args);
// The code of the stmc::Error that f throws (a test failure if it throws none).
ErrorCode error_code_of(const std::function<void()>& f);
// The message of the stmc::Error that f throws ("" and a test failure when it throws none).
std::string error_message_of(const std::function<void()>& f);

}  // namespace stmc::test

#define STMC_SKIP_WITHOUT_STMC_BINARY()                                          \
  do {                                                                           \
    if (::stmc::test::stmc_binary().empty())                                     \
      GTEST_SKIP() << "no stmc binary in this build (the sanitizer unit tests)"; \
  } while (0)
