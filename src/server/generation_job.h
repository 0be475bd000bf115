// What `stmc serve`'s worker runs for one job: the engine's sample() of the plan made when the
// job was submitted (with its clean-up, GenerateOptions::cleanup) and the result's diagnostics
// (eval/motion_diagnostics.h) for the job's status ("diagnostics", docs/api.md).
#pragma once

#include <functional>

#include "eval/motion_diagnostics.h"
#include "server/job_queue.h"
#include "stmc/engine.h"

namespace stmc::server {

// Adds the prompts' evaluator scores to a result's diagnostics (the program installs the
// shipped evaluator's PromptScorer); may throw, which leaves them out.
using PromptScoring =
    std::function<void(const Motion& motion, const Timeline& timeline, eval::MotionDiagnostics&)>;

// Samples job.plan with `options` (the job's, with progress and cancel).
JobResult run_generation_job(Engine& engine, const JobRequest& job, const GenerateOptions& options,
                             const PromptScoring& score = nullptr);

// Samples the jobs' plans together (one Engine::sample call: the same denoiser forwards;
// `options.seeds` holds each job's seed), each result with its own diagnostics.
std::vector<JobResult> run_generation_batch(Engine& engine,
                                            const std::vector<const JobRequest*>& jobs,
                                            const GenerateOptions& options,
                                            const PromptScoring& score = nullptr);

}  // namespace stmc::server
