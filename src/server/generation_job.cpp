#include "server/generation_job.h"

#include <utility>

#include "eval/motion_diagnostics.h"

namespace stmc::server {

JobResult run_generation_job(Engine& engine, const Timeline& timeline,
                             const GenerateOptions& options) {
  GenerateStats stats;
  Motion m = engine.generate(timeline, options, &stats);
  const eval::MotionDiagnostics d =
      eval::diagnose_motion(m, timeline, stats.cleanup.empty() ? nullptr : &stats.cleanup.front());
  std::string diagnostics = eval::diagnostics_json(d).dump();
  return JobResult(std::move(m), std::move(diagnostics));
}

}  // namespace stmc::server
