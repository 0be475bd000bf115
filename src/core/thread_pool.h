// A fork-join pool whose idle workers wait passively (issue 25 item 3).
//
// OpenMP (libgomp) and OpenBLAS's pthreads pool keep idle workers spinning (busy loops, or
// sched_yield) between parallel regions; on a machine whose cores are shared, that spinning takes
// the cores other work needs, which made two threads slower than one on a 2-vCPU VM. Here a
// worker spins for a short, bounded time (kSpinMicroseconds) after its last task, in case the
// next one follows at once, as a layer's regions do, and then sleeps on a condition variable
// until work comes. The caller of run() is worker 0 and does its share. Torch-free.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace stmc::core {

class ForkJoinPool {
 public:
  // How long an idle worker polls for the next task before it sleeps.
  static constexpr int kSpinMicroseconds = 50;

  ForkJoinPool() = default;
  ~ForkJoinPool();
  ForkJoinPool(const ForkJoinPool&) = delete;
  ForkJoinPool& operator=(const ForkJoinPool&) = delete;

  // The process's pool (workers are started on first use, never more than asked for).
  static ForkJoinPool& shared();

  // Runs fn(w) for w = 0 .. n-1, w = 0 on the calling thread, the others on workers, and returns
  // when every call has returned. n <= 1, or a call from inside a task, runs fn(0..n-1) inline
  // on the caller. The first exception of any call is rethrown here, after all have finished.
  // One run at a time: a second thread calling run() while one is in progress waits for it.
  void run(int n, const std::function<void(int worker)>& fn);

  // Workers started so far (not counting callers).
  int workers() const;

 private:
  void ensure_workers(int n);
  void worker_main(int index, uint64_t seen);

  mutable std::mutex run_mu_;  // one run() at a time
  std::mutex mu_;
  std::condition_variable wake_;
  std::vector<std::thread> threads_;
  const std::function<void(int)>* task_ = nullptr;
  int task_n_ = 0;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<int> sleepers_{0};
  bool stop_ = false;
  std::exception_ptr error_;
  std::mutex error_mu_;
};

}  // namespace stmc::core
