#include "server/generation_job.h"

#include <utility>

#include "eval/motion_diagnostics.h"

namespace stmc::server {

JobResult run_generation_job(Engine& engine, const Timeline& timeline,
                             const GenerateOptions& options,
                             const evalmodel::PromptScorer* scorer) {
  GenerateStats stats;
  Motion m = engine.generate(timeline, options, &stats);
  eval::MotionDiagnostics d =
      eval::diagnose_motion(m, timeline, stats.cleanup.empty() ? nullptr : &stats.cleanup.front());
  // The scores are extras: a failure to score leaves them null, never fails the job.
  if (scorer != nullptr) {
    try {
      scorer->score(m, timeline, d);
    } catch (const std::exception&) {
    }
  }
  std::string diagnostics = eval::diagnostics_json(d).dump();
  return JobResult(std::move(m), std::move(diagnostics));
}

}  // namespace stmc::server
