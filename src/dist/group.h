// Several processes working as one (docs/distributed.md): the launch environment of torchrun,
// Slurm or a hand launch, and a c10d process group over it (libtorch's TCPStore for the
// rendezvous and the key-value store, ProcessGroupGloo for the collectives; NCCL where libtorch
// was built with it). No transport of our own: every byte goes through c10d.
//
// Every call names what it was doing in its error, and fails rather than hangs: a rank that
// dies closes its sockets (the others' next collective throws at once), and a rank that stops
// answering is given up on after GroupOptions::timeout_s. Torch-free interface; the tensor
// level for the gradient reducer is in dist/gradient_reducer.h.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace stmc::dist {

// The process's place in the job, from the environment torchrun and `srun` set:
//   RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT (required), LOCAL_RANK (optional);
//   under Slurm without RANK/WORLD_SIZE: SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID.
// Errors name the variable and what it holds.
struct LaunchEnv {
  int rank = 0;
  int world = 1;
  int local_rank = -1;  // -1: not given
  std::string master_addr;
  int master_port = 0;
};
LaunchEnv launch_env_from_environment();

struct GroupOptions {
  std::string backend = "gloo";  // "gloo" or "nccl" (CUDA builds of libtorch only)
  // Seconds a collective, the rendezvous or a store wait may take before it is an error
  // (PyTorch's default is 30 min as well).
  double timeout_s = 1800;
};

class Group {
 public:
  // Rendezvous of all WORLD_SIZE ranks at MASTER_ADDR:MASTER_PORT (rank 0 serves the store),
  // then the backend's process group. Throws Error(kIo) naming the address when it fails.
  static std::unique_ptr<Group> connect(const LaunchEnv& env, const GroupOptions& options = {});
  ~Group();
  Group(const Group&) = delete;
  Group& operator=(const Group&) = delete;

  int rank() const;
  int world() const;
  bool is_root() const { return rank() == 0; }
  double timeout_s() const;
  const std::string& backend() const;

  void barrier(const std::string& what);
  // Element-wise sum / max over the ranks, in place (float64 on the wire).
  void allreduce_sum(std::vector<double>& values, const std::string& what);
  void allreduce_max(std::vector<double>& values, const std::string& what);
  // Every rank must pass the same `value` (a config, a data fingerprint): throws on every rank,
  // naming `what`, when one differs.
  void check_same(const std::string& value, const std::string& what);
  // `bytes` of rank `root` on every rank (sizes may differ before the call).
  void broadcast_bytes(std::string& bytes, int root, const std::string& what);

  // The rendezvous store (shared by all ranks): an atomic counter, and keys that a rank sets
  // and others wait for.
  int64_t store_add(const std::string& key, int64_t delta);
  void store_set(const std::string& key, const std::string& value);
  std::string store_get(const std::string& key);  // waits up to timeout_s for the key

  // "rank R of W": for messages.
  std::string where() const;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  explicit Group(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Job numbers 0, 1, 2, … handed out over all ranks, each once, from the group's store (a rank
// that is free takes the next). Every rank constructs it at the same point; each construction
// with the same name is a fresh count (a run id from rank 0).
class SharedCounter {
 public:
  SharedCounter(Group& group, const std::string& name);
  int64_t next();

 private:
  Group& group_;
  std::string key_;
};

}  // namespace stmc::dist
