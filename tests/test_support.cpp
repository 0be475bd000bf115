#include "test_support.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

namespace stmc::test {

std::string golden_dir() {
  const char* env = std::getenv("STMC_GOLDEN_DIR");
  if (env != nullptr && *env != '\0') return env;
  return STMC_DEFAULT_GOLDEN_DIR;
}

std::string golden_path(const std::string& rel) {
  return golden_dir() + "/" + rel;
}

std::string stmc_binary() {
  return STMC_BINARY_PATH;
}

std::string source_dir() {
  return STMC_SOURCE_DIR;
}

std::string temp_dir(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path p = fs::temp_directory_path() / ("stmc_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

int run_stmc(const std::string& args) {
  const std::string cmd = stmc_binary() + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

ErrorCode error_code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.code();
  }
  ADD_FAILURE() << "no error";
  return ErrorCode::kInternal;
}

std::string error_message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

}  // namespace stmc::test
