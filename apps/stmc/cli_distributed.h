// The options every `--distributed` sub-command shares (train, eval run, generate --batch) and
// the connection they make (docs/distributed.md).
#pragma once

#ifdef STMC_WITH_TORCH
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <string>

#include "dist/group.h"

namespace stmc::app {

struct DistArgs {
  bool on = false;
  double timeout_s = 1800;
  std::string backend = "gloo";
};

inline void add_distributed_options(CLI::App* sub, DistArgs& a, const std::string& what) {
  sub->add_flag("--distributed", a.on,
                what +
                    " over the ranks of RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT "
                    "(torchrun, srun; docs/distributed.md)");
  sub->add_option("--dist-timeout", a.timeout_s,
                  "seconds a rank waits for the others before it fails (default 1800)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--dist-backend", a.backend, "c10d backend (gloo)");
}

// The group when --distributed was given (nullptr otherwise); says on stderr that it joined.
inline std::unique_ptr<dist::Group> connect_if_distributed(const DistArgs& a,
                                                           const std::string& command) {
  if (!a.on) return nullptr;
  const dist::LaunchEnv env = dist::launch_env_from_environment();
  dist::GroupOptions go;
  go.timeout_s = a.timeout_s;
  go.backend = a.backend;
  std::unique_ptr<dist::Group> g = dist::Group::connect(env, go);
  std::cerr << command << ": " << g->where() << " joined at " << env.master_addr << ":"
            << env.master_port << std::endl;
  return g;
}

}  // namespace stmc::app
#endif
