#include "dist/gradient_reducer.h"

#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>

#include "dist/group_impl.h"
#include "stmc/error.h"

namespace stmc::dist {

GradientReducer::GradientReducer(Group& group, std::vector<torch::Tensor> params,
                                 int64_t bucket_bytes, int64_t first_bucket_bytes)
    : group_(group), params_(std::move(params)) {
  const size_t n = params_.size();
  bucket_of_.assign(n, -1);
  offset_of_.assign(n, 0);
  seen_.assign(n, false);
  int64_t cap = first_bucket_bytes, filled = 0;
  for (size_t k = n; k-- > 0;) {
    const torch::Tensor& p = params_[k];
    if (p.scalar_type() != torch::kFloat32)
      throw Error(ErrorCode::kInternal, "gradient reducer: parameters must be float32");
    const int64_t bytes = p.numel() * 4;
    if (buckets_.empty() || (filled > 0 && filled + bytes > cap)) {
      if (!buckets_.empty()) cap = bucket_bytes;
      buckets_.emplace_back();
      filled = 0;
    }
    Bucket& b = buckets_.back();
    bucket_of_[k] = static_cast<int>(buckets_.size() - 1);
    offset_of_[k] = filled / 4;
    b.params.push_back(k);
    filled += bytes;
    bytes_ += bytes;
  }
  for (Bucket& b : buckets_) {
    int64_t numel = 0;
    for (size_t k : b.params) numel += params_[k].numel();
    b.flat = torch::zeros({numel}, torch::kFloat32);
  }
  for (size_t k = 0; k < n; ++k)
    hooks_.push_back(params_[k].register_hook([this, k](torch::Tensor g) { on_grad(k, g); }));
}

GradientReducer::~GradientReducer() {
  for (size_t k = 0; k < hooks_.size(); ++k) params_[k].remove_hook(hooks_[k]);
}

void GradientReducer::prepare() {
  for (Bucket& b : buckets_) {
    b.ready = 0;
    b.launched = false;
    b.work.reset();
    b.error.clear();
  }
  std::fill(seen_.begin(), seen_.end(), false);
  next_launch_ = 0;
  armed_ = true;
}

void GradientReducer::on_grad(size_t i, const torch::Tensor& g) {
  if (!armed_ || seen_[i]) return;
  seen_[i] = true;
  torch::NoGradGuard no_grad;
  Bucket& b = buckets_[static_cast<size_t>(bucket_of_[i])];
  torch::Tensor view = b.flat.narrow(0, offset_of_[i], g.numel()).view(g.sizes());
  const torch::Tensor& acc = params_[i].grad();
  if (acc.defined())
    torch::add_out(view, acc, g);
  else
    view.copy_(g);
  ++b.ready;
  launch_ready();
}

void GradientReducer::fill_missing(Bucket& b) {
  torch::NoGradGuard no_grad;
  for (size_t k : b.params) {
    if (seen_[k]) continue;
    seen_[k] = true;
    torch::Tensor view = b.flat.narrow(0, offset_of_[k], params_[k].numel());
    const torch::Tensor& acc = params_[k].grad();
    if (acc.defined())
      view.copy_(acc.reshape({-1}));
    else
      view.zero_();
    ++b.ready;
  }
}

void GradientReducer::launch_ready() {
  while (next_launch_ < buckets_.size()) {
    Bucket& b = buckets_[next_launch_];
    if (b.ready < static_cast<int>(b.params.size())) return;
    std::vector<torch::Tensor> t = {b.flat};
    // Errors of an asynchronous all-reduce surface in finish()'s wait.
    try {
      b.work = group_.impl().pg->allreduce(t);
    } catch (const std::exception& e) {
      b.work.reset();
      b.error = e.what();
    }
    b.launched = true;
    ++next_launch_;
  }
}

void GradientReducer::finish(const std::string& what) {
  if (!armed_) throw Error(ErrorCode::kInternal, "gradient reducer: finish() without prepare()");
  armed_ = false;
  Group::Impl& s = group_.impl();
  s.guarded(what, [&] {
    for (Bucket& b : buckets_) {
      if (!b.launched) {
        fill_missing(b);
        std::vector<torch::Tensor> t = {b.flat};
        b.work = s.pg->allreduce(t);
        b.launched = true;
      }
      if (!b.work) throw std::runtime_error(b.error);
      b.work->wait();
    }
  });
  torch::NoGradGuard no_grad;
  for (size_t k = 0; k < params_.size(); ++k) {
    const Bucket& b = buckets_[static_cast<size_t>(bucket_of_[k])];
    const torch::Tensor sum = b.flat.narrow(0, offset_of_[k], params_[k].numel());
    torch::Tensor& grad = params_[k].mutable_grad();
    if (grad.defined())
      grad.copy_(sum.view(grad.sizes()));
    else
      grad = sum.view(params_[k].sizes()).clone();
  }
}

}  // namespace stmc::dist
