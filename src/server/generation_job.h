// What `stmc serve`'s worker runs for one job: the engine's generate() (with its clean-up,
// GenerateOptions::cleanup) and the result's diagnostics (eval/motion_diagnostics.h) for the
// job's status ("diagnostics", docs/api.md).
#pragma once

#include "evalmodel/prompt_scores.h"
#include "server/job_queue.h"
#include "stmc/engine.h"

namespace stmc::server {

// `scorer`: fills the prompts' evaluator percentiles when given (evalmodel/prompt_scores.h).
JobResult run_generation_job(Engine& engine, const Timeline& timeline,
                             const GenerateOptions& options,
                             const evalmodel::PromptScorer* scorer = nullptr);

}  // namespace stmc::server
