// The c10d objects behind dist::Group (internal to src/dist).
#pragma once

#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>
#include <torch/csrc/distributed/c10d/Store.hpp>

#include <functional>
#include <string>

#include "dist/group.h"

namespace stmc::dist {

struct Group::Impl {
  int rank = 0, world = 1;
  double timeout_s = 0;
  std::string backend, addr;
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroup> pg;
  // "distributed (rank R of W): WHAT failed: MESSAGE" as Error(kIo), with the likely causes.
  [[noreturn]] void fail(const std::string& what, const std::string& message) const;
  // Runs `f`, turning c10d's exceptions into fail(what, ...).
  void guarded(const std::string& what, const std::function<void()>& f) const;
};

}  // namespace stmc::dist
