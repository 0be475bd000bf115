// The `stmc` command: sub-commands registered by cmd_*.cpp.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "command.h"
#include "core/json_input.h"
#include "core/malloc_tuning.h"
#include "stmc/engine.h"
#include "stmc/error.h"

namespace stmc::app {
std::vector<Command>& command_registry() {
  static std::vector<Command> registry;
  return registry;
}
// A generation option's flag: "switch_t" -> "--switch-t" (the engine names options as the API).
std::string option_flag(const std::string& field) {
  std::string flag = "--" + field;
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}
}  // namespace stmc::app

int main(int argc, char** argv) {
  // Large tensor buffers are costly to re-fault on small VMs: keep them mapped.
  stmc::core::tune_malloc();

  using namespace stmc::app;
  CLI::App app{"stmc: text-driven 3D human motion generation with multi-track timeline control"};
  app.set_version_flag("--version", "stmc 0.1.0");
  app.require_subcommand(1);

  auto& registry = command_registry();
  std::sort(registry.begin(), registry.end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
  std::function<int()> action;
  for (auto& cmd : registry) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.help);
    auto run = std::make_shared<std::function<int()>>(cmd.setup(sub));
    sub->callback([run, &action] { action = *run; });
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitBadInput;
  }
  try {
    return action ? action() : kExitBadInput;
  } catch (const stmc::OptionError& e) {
    // The engine's reason after the command line's name of the option.
    const std::string message = option_flag(e.field()) + ": " + e.reason();
    std::fprintf(stderr, "error: %s\n", stmc::core::bounded_message(message).c_str());
    return kExitBadInput;
  } catch (const stmc::Error& e) {
    // Bounded: no input can make the message large (it quotes excerpts; this is the backstop).
    std::fprintf(stderr, "error: %s\n", stmc::core::bounded_message(e.what()).c_str());
    const bool bad_input = e.code() == stmc::ErrorCode::kInvalidInput ||
                           e.code() == stmc::ErrorCode::kFormat ||
                           e.code() == stmc::ErrorCode::kUnsupported;
    return bad_input ? kExitBadInput : kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", stmc::core::bounded_message(e.what()).c_str());
    return kExitFailure;
  }
}
