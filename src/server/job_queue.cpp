#include "server/job_queue.h"

#include <cstdio>
#include <exception>

#include "stmc/error.h"

namespace stmc::server {

struct JobQueue::Job {
  std::string id;
  JobRequest request;
  std::shared_ptr<const Motion> skeleton_from;  // kDone edits: the base motion
  JobStatus status = JobStatus::kQueued;
  int step = 0;
  int total = 0;
  std::string error;
  std::vector<std::string> notes;
  std::shared_ptr<const Motion> motion;
  std::string diagnostics;
  std::atomic<bool> cancel{false};
};

const char* job_status_name(JobStatus status) {
  switch (status) {
    case JobStatus::kQueued:
      return "queued";
    case JobStatus::kRunning:
      return "running";
    case JobStatus::kDone:
      return "done";
    case JobStatus::kFailed:
      return "failed";
    case JobStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

JobQueue::JobQueue(JobRunner runner, JobQueueLimits limits)
    : runner_(std::move(runner)), limits_(limits), id_rng_(std::random_device{}()) {
  if (limits_.capacity < 1) throw_invalid("the job queue capacity must be at least 1");
  if (limits_.max_finished < 1) throw_invalid("the number of kept results must be at least 1");
  worker_ = std::thread([this] { worker_loop(); });
}

JobQueue::~JobQueue() {
  shutdown();
}

std::string JobQueue::new_id_locked() {
  // 16 hex digits: not guessable by counting, and unique among the kept jobs.
  for (;;) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(id_rng_()));
    if (jobs_.find(buf) == jobs_.end()) return buf;
  }
}

std::optional<std::string> JobQueue::submit(JobRequest request) {
  std::lock_guard<std::mutex> lock(mu_);
  if (stopping_ || static_cast<int>(pending_.size()) >= limits_.capacity) return std::nullopt;
  auto job = std::make_shared<Job>();
  job->id = new_id_locked();
  job->total = request.total_steps;
  job->notes = request.notes;
  job->request = std::move(request);
  jobs_[job->id] = job;
  pending_.push_back(job);
  cv_.notify_all();
  return job->id;
}

JobSnapshot JobQueue::snapshot_locked(const Job& job) const {
  JobSnapshot s;
  s.id = job.id;
  s.status = job.status;
  s.step = job.step;
  s.total = job.total;
  s.error = job.error;
  s.notes = job.notes;
  s.motion = job.motion;
  s.skeleton_from = job.skeleton_from;
  s.diagnostics = job.diagnostics;
  return s;
}

std::optional<JobSnapshot> JobQueue::find(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return snapshot_locked(*it->second);
}

std::optional<JobSnapshot> JobQueue::cancel(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  const std::shared_ptr<Job> job = it->second;
  job->cancel = true;
  if (job->status == JobStatus::kQueued) {
    for (auto p = pending_.begin(); p != pending_.end(); ++p) {
      if (*p == job) {
        pending_.erase(p);
        break;
      }
    }
    job->status = JobStatus::kCancelled;
    finish_locked(job);
  }
  return snapshot_locked(*job);
}

JobQueueCounts JobQueue::counts() const {
  std::lock_guard<std::mutex> lock(mu_);
  JobQueueCounts c;
  c.pending = static_cast<int>(pending_.size());
  c.running = running_ ? 1 : 0;
  c.capacity = limits_.capacity;
  c.finished = static_cast<int>(finished_.size());
  return c;
}

void JobQueue::finish_locked(const std::shared_ptr<Job>& job) {
  finished_.push_back(job->id);
  while (static_cast<int>(finished_.size()) > limits_.max_finished) {
    jobs_.erase(finished_.front());
    finished_.pop_front();
  }
}

void JobQueue::shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
    for (const auto& job : pending_) {
      job->cancel = true;
      job->status = JobStatus::kCancelled;
      finish_locked(job);
    }
    pending_.clear();
    if (running_) running_->cancel = true;
    cv_.notify_all();
  }
  if (worker_.joinable()) worker_.join();
}

void JobQueue::worker_loop() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !pending_.empty(); });
      if (stopping_) return;  // shutdown() cancelled what was queued
      job = pending_.front();
      pending_.pop_front();
      job->status = JobStatus::kRunning;
      running_ = job;
    }
    GenerateOptions options = job->request.options;
    options.cancel = &job->cancel;
    options.progress = [this, job](int step, int total) {
      std::lock_guard<std::mutex> lock(mu_);
      job->step = step;
      job->total = total;
    };
    std::vector<std::string> notes;
    std::shared_ptr<const Motion> motion;
    std::string diagnostics;
    JobStatus status = JobStatus::kDone;
    std::string error;
    // The runner's failures become the job's status; nothing escapes the worker thread.
    try {
      JobResult r = runner_(job->request, options, notes);
      motion = std::make_shared<const Motion>(std::move(r.motion));
      diagnostics = std::move(r.diagnostics);
    } catch (const Error& e) {
      status = e.code() == ErrorCode::kCancelled ? JobStatus::kCancelled : JobStatus::kFailed;
      error = e.code() == ErrorCode::kCancelled ? "cancelled" : e.what();
    } catch (const std::exception& e) {
      status = JobStatus::kFailed;
      error = std::string("internal error: ") + e.what();
    } catch (...) {
      status = JobStatus::kFailed;
      error = "internal error: unknown exception";
    }
    std::lock_guard<std::mutex> lock(mu_);
    job->notes.insert(job->notes.end(), notes.begin(), notes.end());
    job->status = status;
    job->error = error;
    job->motion = std::move(motion);
    job->diagnostics = std::move(diagnostics);
    job->skeleton_from = job->request.options.edit_base;  // an edit: written on its base's bones
    job->request = JobRequest();                          // the timeline is no longer needed
    running_.reset();
    finish_locked(job);
  }
}

}  // namespace stmc::server
