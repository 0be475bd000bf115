// Shared helpers for the tests: where the golden files and the stmc binary are.
#pragma once

#include <string>

namespace stmc::test {

// $STMC_GOLDEN_DIR, else ../shared/golden beside the checkout.
std::string golden_dir();
// golden_dir() + "/" + rel.
std::string golden_path(const std::string& rel);
// The built `stmc` command (for CLI tests).
std::string stmc_binary();
// The source tree root.
std::string source_dir();
// A fresh empty temporary folder for this test (removed at process exit is not guaranteed).
std::string temp_dir(const std::string& name);

}  // namespace stmc::test
