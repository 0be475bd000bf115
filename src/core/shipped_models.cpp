#include "stmc/shipped_models.h"

#include <limits.h>
#include <unistd.h>

#include <cstdlib>
#include <vector>

#include "stmc/error.h"

namespace stmc {

namespace {
bool readable(const std::string& p) {
  return access(p.c_str(), R_OK) == 0;
}
}  // namespace

std::string find_shipped_model(const std::string& relative, const std::string& env_var,
                               const std::string& hint) {
  if (const char* env = std::getenv(env_var.c_str()); env != nullptr && *env != '\0') {
    if (!readable(env)) throw_invalid(env_var + "=" + env + ": the file cannot be read");
    return env;
  }
  std::vector<std::string> tried;
  if (readable(relative)) return relative;
  tried.push_back("./" + relative);
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n > 0) {
    std::string dir(buf, static_cast<size_t>(n));
    // <checkout>/build/stmc, <checkout>/build/bench/x, <prefix>/bin/stmc (+ share/stmc).
    for (int up = 0; up < 3; ++up) {
      const size_t slash = dir.find_last_of('/');
      if (slash == std::string::npos || slash == 0) break;
      dir = dir.substr(0, slash);
      for (const std::string& p : {dir + "/" + relative, dir + "/share/stmc/" + relative}) {
        if (readable(p)) return p;
        tried.push_back(p);
      }
    }
  }
  std::string list;
  for (const auto& t : tried) list += (list.empty() ? "" : ", ") + t;
  throw_invalid("no " + relative + " found (looked for " + list + "); " + hint);
}

std::string default_generator_model() {
  return find_shipped_model(kShippedGeneratorModel, "STMC_MODEL",
                            "pass --model FILE, set STMC_MODEL, or train one with `stmc train`");
}

std::string default_body_part_model() {
  return find_shipped_model(kShippedBodyPartModel, "STMC_BODYPARTS_MODEL",
                            "pass --bodyparts-model FILE or build one with `stmc bodyparts train`");
}

}  // namespace stmc
