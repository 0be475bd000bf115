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

JobQueue::JobQueue(JobRunner runner, JobQueueLimits limits, BatchJobRunner batch_runner)
    : runner_(std::move(runner)),
      batch_runner_(std::move(batch_runner)),
      limits_(limits),
      id_rng_(std::random_device{}()) {
  if (limits_.capacity < 1) throw_invalid("the job queue capacity must be at least 1");
  if (limits_.batch < 1) throw_invalid("the batch size must be at least 1");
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
  c.running = static_cast<int>(running_.size());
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
    for (const auto& job : running_) job->cancel = true;
    cv_.notify_all();
  }
  if (worker_.joinable()) worker_.join();
}

void JobQueue::worker_loop() {
  for (;;) {
    std::vector<std::shared_ptr<Job>> batch;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !pending_.empty(); });
      if (stopping_) return;  // shutdown() cancelled what was queued
      batch.push_back(pending_.front());
      pending_.pop_front();
      // The queued jobs of the same settings join it, in queue order.
      const std::string& key = batch.front()->request.batch_key;
      if (batch_runner_ && limits_.batch > 1 && !key.empty()) {
        for (auto p = pending_.begin();
             p != pending_.end() && static_cast<int>(batch.size()) < limits_.batch;) {
          if ((*p)->request.batch_key == key) {
            batch.push_back(*p);
            p = pending_.erase(p);
          } else {
            ++p;
          }
        }
      }
      for (const auto& job : batch) job->status = JobStatus::kRunning;
      running_ = batch;
    }
    // The batch stops when every one of its jobs is cancelled (a lone job: when it is).
    std::atomic<bool> all_cancelled{false};
    GenerateOptions options = batch.front()->request.options;
    options.cancel = batch.size() == 1 ? &batch.front()->cancel : &all_cancelled;
    options.progress = [this, &batch, &all_cancelled](int step, int total) {
      std::lock_guard<std::mutex> lock(mu_);
      bool all = true;
      for (const auto& job : batch) {
        job->step = step;
        job->total = total;
        all = all && job->cancel.load();
      }
      if (all) all_cancelled = true;
    };
    std::vector<std::vector<std::string>> notes(batch.size());
    std::vector<std::shared_ptr<const Motion>> motions(batch.size());
    std::vector<std::string> diagnostics(batch.size());
    JobStatus status = JobStatus::kDone;
    std::string error;
    // The runner's failures become the jobs' status; nothing escapes the worker thread.
    try {
      std::vector<JobResult> results;
      if (batch.size() == 1) {
        results.push_back(runner_(batch.front()->request, options, notes.front()));
      } else {
        std::vector<const JobRequest*> requests;
        for (const auto& job : batch) {
          requests.push_back(&job->request);
          options.seeds.push_back(job->request.options.seed);
        }
        results = batch_runner_(requests, options);
        if (results.size() != batch.size())
          throw_internal("the batch runner returned " + std::to_string(results.size()) +
                         " results for " + std::to_string(batch.size()) + " jobs");
      }
      for (size_t i = 0; i < batch.size(); ++i) {
        motions[i] = std::make_shared<const Motion>(std::move(results[i].motion));
        diagnostics[i] = std::move(results[i].diagnostics);
      }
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
    for (size_t i = 0; i < batch.size(); ++i) {
      const std::shared_ptr<Job>& job = batch[i];
      job->notes.insert(job->notes.end(), notes[i].begin(), notes[i].end());
      // A job cancelled while its batch ran on ends cancelled, its motion dropped.
      const bool cancelled_alone =
          batch.size() > 1 && status == JobStatus::kDone && job->cancel.load();
      job->status = cancelled_alone ? JobStatus::kCancelled : status;
      job->error = cancelled_alone ? "cancelled" : error;
      if (!cancelled_alone) {
        job->motion = std::move(motions[i]);
        job->diagnostics = std::move(diagnostics[i]);
      }
      job->skeleton_from = job->request.options.edit_base;  // an edit: on its base's bones
      job->request = JobRequest();                          // the timeline is no longer needed
      finish_locked(job);
    }
    running_.clear();
  }
}

}  // namespace stmc::server
