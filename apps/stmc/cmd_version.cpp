// `stmc info`: what this build contains (for bug reports).
#include <cstdio>

#include "command.h"

namespace {
STMC_REGISTER_COMMAND("info", "Print the build configuration", [](CLI::App*) {
  return [] {
    std::printf("stmc 0.1.0\nbuild: C++%ld\n", static_cast<long>(__cplusplus / 100 % 100));
    return 0;
  };
});
}  // namespace
