#include "dist/group.h"

#include <torch/torch.h>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <chrono>
#include <cstdlib>
#include <cstring>

#include "dist/group_impl.h"
#include "stmc/error.h"

namespace stmc::dist {

namespace {

const char* env_or_null(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}

int env_int(const char* name, const char* value, int lo, int hi) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(value, &end, 10);
  if (errno != 0 || end == value || *end != '\0' || v < lo || v > hi)
    throw_invalid(std::string("distributed: environment variable ") + name + " is \"" + value +
                  "\"; expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                  "]");
  return static_cast<int>(v);
}

std::chrono::milliseconds millis(double s) {
  return std::chrono::milliseconds(static_cast<int64_t>(s * 1000.0));
}

bool is_loopback(const std::string& addr) {
  return addr == "localhost" || addr.rfind("127.", 0) == 0 || addr == "::1";
}

}  // namespace

LaunchEnv launch_env_from_environment() {
  LaunchEnv e;
  const char* rank = env_or_null("RANK");
  const char* world = env_or_null("WORLD_SIZE");
  const char* local = env_or_null("LOCAL_RANK");
  const char* rank_name = "RANK";
  const char* world_name = "WORLD_SIZE";
  const char* local_name = "LOCAL_RANK";
  if (!rank && !world && env_or_null("SLURM_PROCID") && env_or_null("SLURM_NTASKS")) {
    rank = env_or_null("SLURM_PROCID");
    world = env_or_null("SLURM_NTASKS");
    rank_name = "SLURM_PROCID";
    world_name = "SLURM_NTASKS";
    if (!local) {
      local = env_or_null("SLURM_LOCALID");
      local_name = "SLURM_LOCALID";
    }
  }
  if (!world)
    throw_invalid(
        "distributed: environment variable WORLD_SIZE is not set (launch with torchrun, srun, "
        "or set RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT: docs/distributed.md)");
  if (!rank) throw_invalid("distributed: environment variable RANK is not set");
  e.world = env_int(world_name, world, 1, 1 << 16);
  e.rank = env_int(rank_name, rank, 0, e.world - 1);
  if (local) e.local_rank = env_int(local_name, local, 0, 1 << 16);
  const char* addr = env_or_null("MASTER_ADDR");
  const char* port = env_or_null("MASTER_PORT");
  if (!addr)
    throw_invalid("distributed: environment variable MASTER_ADDR is not set (the host of rank 0)");
  if (!port)
    throw_invalid(
        "distributed: environment variable MASTER_PORT is not set (a free TCP port on rank 0's "
        "host)");
  e.master_addr = addr;
  e.master_port = env_int("MASTER_PORT", port, 1, 65535);
  return e;
}

void Group::Impl::fail(const std::string& what, const std::string& message) const {
  char t[32];
  std::snprintf(t, sizeof t, "%g", timeout_s);
  throw Error(ErrorCode::kIo, "distributed (rank " + std::to_string(rank) + " of " +
                                  std::to_string(world) + "): " + what + " failed: " + message +
                                  " (another rank has stopped, cannot be reached at " + addr +
                                  ", or did not answer within the timeout of " + t + " s)");
}

void Group::Impl::guarded(const std::string& what, const std::function<void()>& f) const {
  try {
    f();
  } catch (const Error&) {
    throw;
  } catch (const c10::Error& e) {
    std::string m = e.what_without_backtrace();
    const size_t nl = m.find('\n');
    if (nl != std::string::npos) m.resize(nl);
    fail(what, m);
  } catch (const std::exception& e) {
    fail(what, e.what());
  }
}

Group::Group(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Group::~Group() = default;

std::unique_ptr<Group> Group::connect(const LaunchEnv& env, const GroupOptions& options) {
  if (!(options.timeout_s > 0)) throw_invalid("distributed: the timeout must be > 0 s");
  auto impl = std::make_unique<Impl>();
  impl->rank = env.rank;
  impl->world = env.world;
  impl->timeout_s = options.timeout_s;
  impl->backend = options.backend;
  impl->addr = env.master_addr + ":" + std::to_string(env.master_port);
  if (options.backend == "nccl")
    throw_invalid(
        "distributed: backend \"nccl\" reduces CUDA tensors, and this build trains and "
        "generates on the CPU: use \"gloo\"");
  if (options.backend != "gloo")
    throw_invalid("distributed: unknown backend \"" + options.backend + "\" (gloo)");
  Impl& s = *impl;
  s.guarded("the rendezvous at " + s.addr, [&] {
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(env.master_port);
    so.isServer = env.rank == 0;
    so.numWorkers = env.world;
    so.waitWorkers = true;
    so.timeout = millis(options.timeout_s);
    s.store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, so);
  });
  s.guarded("creating the gloo process group", [&] {
    auto o = c10d::ProcessGroupGloo::Options::create();
    // GLOO_SOCKET_IFNAME (as PyTorch): the network interface to use; else the master's address
    // when it is the loopback (one machine), else this host's name.
    if (const char* ifname = env_or_null("GLOO_SOCKET_IFNAME"))
      o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    else if (is_loopback(env.master_addr))
      o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    else
      o->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    o->timeout = millis(options.timeout_s);
    s.pg = c10::make_intrusive<c10d::ProcessGroupGloo>(
        c10::make_intrusive<c10d::PrefixStore>("gloo", s.store), env.rank, env.world, o);
  });
  return std::unique_ptr<Group>(new Group(std::move(impl)));
}

int Group::rank() const {
  return impl_->rank;
}
int Group::world() const {
  return impl_->world;
}
double Group::timeout_s() const {
  return impl_->timeout_s;
}
const std::string& Group::backend() const {
  return impl_->backend;
}
std::string Group::where() const {
  return "rank " + std::to_string(rank()) + " of " + std::to_string(world());
}

void Group::barrier(const std::string& what) {
  impl_->guarded(what, [&] { impl_->pg->barrier()->wait(); });
}

namespace {
void allreduce(Group::Impl& s, std::vector<double>& values, c10d::ReduceOp op,
               const std::string& what) {
  if (values.empty()) return;
  s.guarded(what, [&] {
    std::vector<torch::Tensor> t = {torch::tensor(values, torch::kFloat64)};
    c10d::AllreduceOptions o;
    o.reduceOp = op;
    s.pg->allreduce(t, o)->wait();
    std::memcpy(values.data(), t[0].data_ptr<double>(), values.size() * sizeof(double));
  });
}
}  // namespace

void Group::allreduce_sum(std::vector<double>& values, const std::string& what) {
  allreduce(*impl_, values, c10d::ReduceOp::SUM, what);
}
void Group::allreduce_max(std::vector<double>& values, const std::string& what) {
  allreduce(*impl_, values, c10d::ReduceOp::MAX, what);
}

void Group::check_same(const std::string& value, const std::string& what) {
  // A 64-bit FNV-1a hash, compared as its min and max over the ranks.
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : value) h = (h ^ c) * 1099511628211ull;
  int64_t lo = 0, hi = 0;
  impl_->guarded("comparing " + what, [&] {
    std::vector<torch::Tensor> a = {torch::tensor({static_cast<int64_t>(h)}, torch::kInt64)};
    std::vector<torch::Tensor> b = {a[0].clone()};
    c10d::AllreduceOptions mn, mx;
    mn.reduceOp = c10d::ReduceOp::MIN;
    mx.reduceOp = c10d::ReduceOp::MAX;
    impl_->pg->allreduce(a, mn)->wait();
    impl_->pg->allreduce(b, mx)->wait();
    lo = a[0].item<int64_t>();
    hi = b[0].item<int64_t>();
  });
  if (lo != hi)
    throw_invalid("distributed (" + where() + "): " + what +
                  " differs between the ranks: every rank must be started with the same "
                  "arguments and data");
}

void Group::broadcast_bytes(std::string& bytes, int root, const std::string& what) {
  impl_->guarded(what, [&] {
    std::vector<torch::Tensor> n = {
        torch::tensor({static_cast<int64_t>(bytes.size())}, torch::kInt64)};
    c10d::BroadcastOptions o;
    o.rootRank = root;
    impl_->pg->broadcast(n, o)->wait();
    const int64_t size = n[0].item<int64_t>();
    torch::Tensor data = torch::empty({size}, torch::kUInt8);
    if (rank() == root && size > 0)
      std::memcpy(data.data_ptr<uint8_t>(), bytes.data(), bytes.size());
    if (size > 0) {
      std::vector<torch::Tensor> d = {data};
      impl_->pg->broadcast(d, o)->wait();
    }
    bytes.assign(reinterpret_cast<const char*>(data.data_ptr<uint8_t>()),
                 static_cast<size_t>(size));
  });
}

int64_t Group::store_add(const std::string& key, int64_t delta) {
  int64_t v = 0;
  impl_->guarded("the store's counter \"" + key + "\"",
                 [&] { v = impl_->store->add("stmc/" + key, delta); });
  return v;
}

void Group::store_set(const std::string& key, const std::string& value) {
  impl_->guarded("setting the store's key \"" + key + "\"", [&] {
    impl_->store->set("stmc/" + key, std::vector<uint8_t>(value.begin(), value.end()));
  });
}

std::string Group::store_get(const std::string& key) {
  std::string out;
  impl_->guarded("waiting for the store's key \"" + key + "\"", [&] {
    const std::vector<uint8_t> v = impl_->store->get("stmc/" + key);
    out.assign(v.begin(), v.end());
  });
  return out;
}

SharedCounter::SharedCounter(Group& group, const std::string& name) : group_(group) {
  std::string run_id = group.is_root() ? std::to_string(group.store_add(name + "/runs", 1)) : "";
  group.broadcast_bytes(run_id, 0, "the run id of \"" + name + "\"");
  key_ = name + "/" + run_id + "/next";
}

int64_t SharedCounter::next() {
  return group_.store_add(key_, 1) - 1;
}

}  // namespace stmc::dist
