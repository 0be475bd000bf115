// Sub-command registry of the `stmc` program. Each sub-command lives in its own cmd_*.cpp and
// registers itself with STMC_REGISTER_COMMAND; main() owns argv, error printing and exit codes.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace stmc::app {

// Exit statuses of the program.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // the job failed (I/O, internal)
inline constexpr int kExitBadInput = 2;  // bad input or options: nothing was written

struct Command {
  std::string name;
  std::string help;
  // Adds options to `sub` and returns the action to run when the sub-command is chosen.
  // The action returns the exit status; it may throw stmc::Error.
  std::function<std::function<int()>(CLI::App* sub)> setup;
};

std::vector<Command>& command_registry();

struct CommandRegistrar {
  explicit CommandRegistrar(Command c) { command_registry().push_back(std::move(c)); }
};

}  // namespace stmc::app

#define STMC_CONCAT_INNER(a, b) a##b
#define STMC_CONCAT(a, b) STMC_CONCAT_INNER(a, b)
#define STMC_REGISTER_COMMAND(...)                            \
  static ::stmc::app::CommandRegistrar STMC_CONCAT(stmc_cmd_, \
                                                   __LINE__)(::stmc::app::Command{__VA_ARGS__})
