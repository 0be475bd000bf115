// What `stmc serve`'s worker runs for one job: the engine's generate() (with its clean-up,
// GenerateOptions::cleanup) and the result's diagnostics (eval/motion_diagnostics.h) for the
// job's status ("diagnostics", docs/api.md).
#pragma once

#include "server/job_queue.h"
#include "stmc/engine.h"

namespace stmc::server {

JobResult run_generation_job(Engine& engine, const Timeline& timeline,
                             const GenerateOptions& options);

}  // namespace stmc::server
