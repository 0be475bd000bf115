// Data-parallel gradients (docs/distributed.md): the parameters' gradients summed over the
// ranks of a Group, in buckets that are all-reduced while the backward pass is still running
// (as PyTorch's DistributedDataParallel does; its c10d::Reducer is not usable from Debian's
// libtorch headers, which lack torch/csrc/distributed/autograd/context/context.h).
//
// A hook on each parameter copies its gradient (plus what earlier micro-batches accumulated in
// .grad) into its bucket when autograd produces it; a full bucket is all-reduced asynchronously,
// buckets strictly in order (so every rank issues the same collectives in the same order
// whatever order its gradients come in). Buckets hold the parameters in reverse order, the
// order the backward produces them, the first one small so communication starts early.
#pragma once

#include <torch/torch.h>
#include <torch/csrc/distributed/c10d/Work.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "dist/group.h"

namespace stmc::dist {

class GradientReducer {
 public:
  GradientReducer(Group& group, std::vector<torch::Tensor> params,
                  int64_t bucket_bytes = 25ll << 20, int64_t first_bucket_bytes = 1ll << 20);
  ~GradientReducer();
  GradientReducer(const GradientReducer&) = delete;
  GradientReducer& operator=(const GradientReducer&) = delete;

  // The next backward pass's gradients are summed over the ranks. Backward passes without it
  // only accumulate into .grad locally (the micro-batches before the last).
  void prepare();
  // After that backward: waits for every bucket and writes the sums into the parameters' .grad
  // (a parameter the backward did not reach contributes its .grad, or zeros).
  void finish(const std::string& what);

  int64_t bytes_per_step() const { return bytes_; }  // all-reduced per step (float32)
  int n_buckets() const { return static_cast<int>(buckets_.size()); }

 private:
  struct Bucket {
    std::vector<size_t> params;  // indices into params_
    torch::Tensor flat;          // float32, the parameters' gradients back to back
    int ready = 0;
    bool launched = false;
    c10::intrusive_ptr<c10d::Work> work;
    std::string error;  // why the all-reduce could not start
  };
  void on_grad(size_t i, const torch::Tensor& g);
  void fill_missing(Bucket& b);
  void launch_ready();

  Group& group_;
  std::vector<torch::Tensor> params_;
  std::vector<int> bucket_of_;
  std::vector<int64_t> offset_of_;
  std::vector<bool> seen_;
  std::vector<Bucket> buckets_;
  std::vector<unsigned> hooks_;
  size_t next_launch_ = 0;
  bool armed_ = false;
  int64_t bytes_ = 0;
};

}  // namespace stmc::dist
