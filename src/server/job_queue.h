// The server's generation jobs (docs/api.md): one worker thread runs them one at a time (or, with
// a BatchJobRunner, several of the same settings together), in submission order, behind a bounded
// queue; finished jobs are kept in memory up to a cap (the oldest finished one is evicted first).
// The queue knows nothing of HTTP or of the Engine: the work is a JobRunner, so tests drive it with
// fake runners and no sockets.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "stmc/engine.h"
#include "stmc/motion.h"
#include "stmc/timeline.h"

namespace stmc::server {

enum class JobStatus { kQueued, kRunning, kDone, kFailed, kCancelled };
// "queued", "running", "done", "failed", "cancelled".
const char* job_status_name(JobStatus status);

// A validated request: what the worker needs to generate.
struct JobRequest {
  Timeline timeline;
  Plan plan;                       // the timeline's plan for `options` (Engine::plan)
  GenerateOptions options;         // progress and cancel are set by the queue
  std::vector<std::string> notes;  // body-part autofill and text warnings, for the user
  int total_steps = 0;             // denoising steps it will run (progress before it starts)
  // Jobs with the same non-empty key may be sampled together, in the same denoiser forwards
  // (JobQueueLimits::batch; GenerateOptions::seeds keeps each job's motion its own). The API
  // sets it to the job's options less the seed, for jobs without edits or constraints.
  std::string batch_key;
};

struct JobSnapshot {
  std::string id;
  JobStatus status = JobStatus::kQueued;
  int step = 0;  // denoising steps done
  int total = 0;
  std::string error;  // kFailed: why
  std::vector<std::string> notes;
  std::shared_ptr<const Motion> motion;  // kDone
  // kDone edits (options.base_job): the base motion, whose bone lengths BVH and glTF take, so
  // that the kept frames are written exactly as the base's.
  std::shared_ptr<const Motion> skeleton_from;
  std::string diagnostics;  // kDone: the result's diagnostics (JSON), or empty
};

// What a runner returns: the motion and, optionally, its diagnostics as a JSON object
// (eval/motion_diagnostics.h). A Motion converts, for runners without diagnostics.
struct JobResult {
  JobResult(Motion m) : motion(std::move(m)) {}  // NOLINT: implicit on purpose
  JobResult(Motion m, std::string d) : motion(std::move(m)), diagnostics(std::move(d)) {}
  Motion motion;
  std::string diagnostics;
};

// Runs one job on the worker thread and returns its motion; throws on failure (stmc::Error
// kCancelled when `options.cancel` was set). `options` is the request's with progress and cancel
// filled in; the runner may append notes (e.g. the model's text warnings).
using JobRunner = std::function<JobResult(const JobRequest& request, const GenerateOptions& options,
                                          std::vector<std::string>& notes)>;
// Runs several jobs of one batch_key together: `options` is the first job's with `seeds` (one
// per request, each job's seed), progress and cancel; one result per request, in order. A throw
// fails (or cancels) every job of the batch.
using BatchJobRunner = std::function<std::vector<JobResult>(
    const std::vector<const JobRequest*>& requests, const GenerateOptions& options)>;

struct JobQueueLimits {
  int capacity = 8;       // jobs waiting (not counting the running one); more: rejected
  int max_finished = 32;  // finished jobs (done, failed, cancelled) kept; oldest evicted
  // Jobs run together at most (with a BatchJobRunner): the running job takes the queued jobs of
  // its batch_key, in queue order, up to this many in all. 1: one job at a time.
  int batch = 1;
};

struct JobQueueCounts {
  int pending = 0;  // queued
  int running = 0;  // 0, or the jobs of the running batch
  int capacity = 0;
  int finished = 0;  // kept in memory
};

class JobQueue {
 public:
  // Starts the worker thread. Throws Error(kInvalidInput) for a capacity or cap below 1.
  JobQueue(JobRunner runner, JobQueueLimits limits, BatchJobRunner batch_runner = nullptr);
  ~JobQueue();
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  // The new job's id, or nullopt when `capacity` jobs are already waiting (or after shutdown).
  std::optional<std::string> submit(JobRequest request);
  // nullopt: no such job (never submitted, or evicted).
  std::optional<JobSnapshot> find(const std::string& id) const;
  // A queued job is cancelled at once and never runs; a running one is asked to stop (it ends
  // cancelled after its current denoising step; in a batch, the others run on, and the batch
  // stops once all of its jobs are cancelled); a finished one is left as it is.
  std::optional<JobSnapshot> cancel(const std::string& id);
  JobQueueCounts counts() const;
  const JobQueueLimits& limits() const { return limits_; }

  // Cancels every queued job, asks the running one to stop and joins the worker. Idempotent.
  void shutdown();

 private:
  struct Job;
  void worker_loop();
  void finish_locked(const std::shared_ptr<Job>& job);  // records it, evicts the oldest
  JobSnapshot snapshot_locked(const Job& job) const;
  std::string new_id_locked();

  JobRunner runner_;
  BatchJobRunner batch_runner_;
  JobQueueLimits limits_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Job>> pending_;
  std::unordered_map<std::string, std::shared_ptr<Job>> jobs_;
  std::deque<std::string> finished_;  // ids, oldest first
  std::vector<std::shared_ptr<Job>> running_;
  bool stopping_ = false;
  std::mt19937_64 id_rng_;
  std::thread worker_;  // last: started once everything above exists
};

}  // namespace stmc::server
