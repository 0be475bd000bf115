// The libtorch sub-commands of `stmc eval` (train, retrieval, run), defined in
// cmd_eval_torch.cpp and added by cmd_eval.cpp.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace stmc::app {

// Adds the sub-commands to `eval`; the returned action runs whichever was parsed.
std::function<int()> add_torch_eval_commands(CLI::App* eval);

}  // namespace stmc::app
