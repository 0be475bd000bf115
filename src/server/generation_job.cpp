#include "server/generation_job.h"

#include <utility>
#include <vector>

namespace stmc::server {

namespace {

JobResult finish_job(Motion m, const JobRequest& job, const CleanupReport* cleanup,
                     const PromptScoring& score) {
  eval::MotionDiagnostics d = eval::diagnose_motion(m, job.timeline, cleanup);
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

}  // namespace

JobResult run_generation_job(Engine& engine, const JobRequest& job, const GenerateOptions& options,
                             const PromptScoring& score) {
  GenerateStats stats;
  Motion m = engine.sample(job.plan, options, &stats);
  return finish_job(std::move(m), job, stats.cleanup.empty() ? nullptr : &stats.cleanup.front(),
                    score);
}

std::vector<JobResult> run_generation_batch(Engine& engine,
                                            const std::vector<const JobRequest*>& jobs,
                                            const GenerateOptions& options,
                                            const PromptScoring& score) {
  std::vector<Plan> plans;
  for (const JobRequest* j : jobs) plans.push_back(j->plan);
  GenerateStats stats;
  std::vector<Motion> motions = engine.sample(plans, options, &stats);
  std::vector<JobResult> out;
  for (size_t i = 0; i < motions.size(); ++i)
    out.push_back(finish_job(std::move(motions[i]), *jobs[i],
                             i < stats.cleanup.size() ? &stats.cleanup[i] : nullptr, score));
  return out;
}

}  // namespace stmc::server
