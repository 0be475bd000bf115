#include "core/thread_pool.h"

#include <chrono>
#include <utility>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define STMC_CPU_RELAX() _mm_pause()
#elif defined(__aarch64__)
#define STMC_CPU_RELAX() __asm__ __volatile__("yield")
#else
#define STMC_CPU_RELAX() std::this_thread::yield()
#endif

namespace stmc::core {
namespace {

thread_local bool t_in_task = false;

struct InTask {
  InTask() { t_in_task = true; }
  ~InTask() { t_in_task = false; }
};

}  // namespace

ForkJoinPool::~ForkJoinPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

ForkJoinPool& ForkJoinPool::shared() {
  // Never destroyed: workers may still be asleep when static destructors run.
  static ForkJoinPool* pool = new ForkJoinPool();
  return *pool;
}

int ForkJoinPool::workers() const {
  std::lock_guard<std::mutex> lock(run_mu_);
  return static_cast<int>(threads_.size());
}

void ForkJoinPool::ensure_workers(int n) {
  while (static_cast<int>(threads_.size()) < n) {
    const int index = static_cast<int>(threads_.size()) + 1;
    // The generation the worker has seen is taken here, before run() announces its task: a
    // thread that starts late must still find that task new.
    const uint64_t seen = generation_.load(std::memory_order_acquire);
    threads_.emplace_back([this, index, seen] { worker_main(index, seen); });
  }
}

void ForkJoinPool::run(int n, const std::function<void(int)>& fn) {
  if (n <= 1 || t_in_task) {
    for (int w = 0; w < std::max(n, 1); ++w) fn(w);
    return;
  }
  std::lock_guard<std::mutex> run_lock(run_mu_);
  ensure_workers(n - 1);
  {
    std::lock_guard<std::mutex> lock(mu_);
    task_ = &fn;
    task_n_ = n;
    error_ = nullptr;
    pending_.store(n - 1, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
  }
  if (sleepers_.load(std::memory_order_acquire) > 0) wake_.notify_all();
  {
    InTask in;
    try {
      fn(0);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mu_);
      if (!error_) error_ = std::current_exception();
    }
  }
  // The caller's share is done: wait for the workers' (they are running, so a spin is short).
  for (int i = 0; pending_.load(std::memory_order_acquire) > 0; ++i) {
    if (i < 4096)
      STMC_CPU_RELAX();
    else
      std::this_thread::yield();
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    task_ = nullptr;
  }
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void ForkJoinPool::worker_main(int index, uint64_t seen) {
  for (;;) {
    // Poll briefly: the next region of a forward usually follows within microseconds.
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::microseconds(kSpinMicroseconds);
    int i = 0;
    while (generation_.load(std::memory_order_acquire) == seen) {
      STMC_CPU_RELAX();
      if ((++i & 63) == 0 && std::chrono::steady_clock::now() >= until) break;
    }
    const std::function<void(int)>* task = nullptr;
    int n = 0;
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (generation_.load(std::memory_order_acquire) == seen) {
        sleepers_.fetch_add(1, std::memory_order_acq_rel);
        wake_.wait(lock, [&] { return generation_.load(std::memory_order_acquire) != seen; });
        sleepers_.fetch_sub(1, std::memory_order_acq_rel);
      }
      seen = generation_.load(std::memory_order_acquire);
      if (stop_) return;
      task = task_;
      n = task_n_;
    }
    if (task == nullptr || index >= n) continue;  // a run with fewer workers than we have
    {
      InTask in;
      try {
        (*task)(index);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mu_);
        if (!error_) error_ = std::current_exception();
      }
    }
    pending_.fetch_sub(1, std::memory_order_acq_rel);
  }
}

}  // namespace stmc::core
