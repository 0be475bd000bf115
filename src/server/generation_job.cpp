#include "server/generation_job.h"

#include <utility>

namespace stmc::server {

JobResult run_generation_job(Engine& engine, const JobRequest& job, const GenerateOptions& options,
                             const PromptScoring& score) {
  GenerateStats stats;
  Motion m = engine.sample(job.plan, options, &stats);
  eval::MotionDiagnostics d = eval::diagnose_motion(
      m, job.timeline, stats.cleanup.empty() ? nullptr : &stats.cleanup.front());
  // The scores are extras: a failure to score leaves them null, never fails the job.
  if (score) {
    try {
      score(m, job.timeline, d);
    } catch (const std::exception&) {
    }
  }
  std::string diagnostics = eval::diagnostics_json(d).dump();
  return JobResult(std::move(m), std::move(diagnostics));
}

}  // namespace stmc::server
