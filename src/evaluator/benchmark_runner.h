// `stmc eval run`: every timeline of a benchmark with every method through the engine
// (include/stmc/engine.h), the motions cached per timeline and method (resumable), then the
// paper-style table (spec §10, §13): a ground-truth row first, then one row per method.
//
// Per method and timeline i (seed i, so methods see the same noise seed):
//   - semantic crops: each original interval [start, end) of the timeline (the One Text
//     baseline: its whole motion, reused for every text), embedded with the evaluator; R@1/R@3
//     among the benchmark's atomic texts, M2T against the text, M2M against the text's
//     ground-truth prototype (the normalized mean of its test clips' embeddings). Crops whose
//     text the benchmark does not cover are counted apart.
//   - FID+: five random 5 s crops per motion (seeded by i) against the statistics of the
//     ground-truth test clips' embeddings;
//   - transition distance (cm) at every interior boundary (One Text: N//4, 2N//4, 3N//4), foot
//     skating (cm/s) and peak seam jerk (m/s³) at the same points (src/eval/motion_metrics.h).
// Ground-truth row: the test clips against their own texts, M2M against the leave-one-out
// prototype, FID 0 by definition, transitions at the clips' quarter points.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "eval/retrieval_metrics.h"
#include "stmc/engine.h"

namespace stmc::dist {
class Group;
}

namespace stmc::evaluator {

struct BenchmarkRunOptions {
  std::string benchmark;  // manifest (bench/mtt/*.json)
  std::string data_dir;   // the dataset the ground truth refers to
  std::string model;      // generator model file
  std::string evaluator;  // evaluator model file
  std::string out_dir;    // cache + results
  std::vector<std::string> methods = {"stmc", "sinc", "sinc-lerp", "onetext", "singletrack"};
  int steps = 0;
  std::optional<SamplerKind> sampler;  // unset: the model's (Engine::default_sampler)
  std::optional<int> switch_t;         // hybrid; unset: the model's (Engine::default_switch_t)
  std::optional<CropContext> context;  // unset: the model's (Engine::default_context)
  std::optional<double> overlap_s;
  std::optional<double> guidance;  // unset: the model's (Engine::default_guidance)
  int limit = 0;                   // first N timelines (0: all)
  // Measure the motions after clean_motion (stmc/cleanup.h). The cache always holds the motions
  // as decoded, so a run with and one without share the generations.
  bool cleanup = false;
  CleanupOptions cleanup_options;
  int threads = 1;
  // Timelines generated together, in the same denoiser forwards (GenerateOptions::seeds: each
  // with its own seed, so each gets the motion it gets alone, up to float rounding). The cache
  // and the table do not depend on it; the seconds per timeline are the batch's wall time over
  // its size.
  int batch = 1;
  Precision precision = Precision::kFp32;  // GenerateOptions::precision
  // done, total, what: called before each generation and once at the end.
  std::function<void(int, int, const std::string&)> progress;
  // Sharded (docs/distributed.md): the ranks of `group` take the (timeline, method) generations
  // one at a time from a counter in the group's store (so a fast rank takes more) and write each
  // to the cache, which must be one folder all ranks see; rank 0 then scores everything from the
  // cache, as one process does. Seeds are per timeline, so the table is one process's; the
  // other ranks return no rows.
  dist::Group* group = nullptr;
};

struct MethodRow {
  std::string method;  // "ground truth" for the first row
  eval::SemanticScores semantic;
  double fid = 0;
  double trans_cm = 0;
  double skate_cm_s = 0;
  double sliding_ratio = 0;
  double seam_jerk = 0;
  double penetration_cm = 0;  // mean over motions of the deepest joint below the floor (z = 0)
  int timelines = 0;
  int uncovered_crops = 0;
  double seconds_per_timeline = 0;  // generation wall time (measured when generated, cached)
  int generated = 0;                // timelines generated in this run (the rest from the cache)
};

struct BenchmarkRunResult {
  std::vector<MethodRow> rows;
  std::string markdown;
  std::string json;
};

// Writes OUT/<stem>.{md,json}: "results" for the whole benchmark, "results-limitN" with
// --limit N, so a quick look never overwrites the full run's tables.
BenchmarkRunResult run_benchmark(const BenchmarkRunOptions& options);
std::string results_stem(const BenchmarkRunOptions& options);

// The table and the JSON of rows (used by run_benchmark; exposed for tests).
std::string format_markdown(const std::vector<MethodRow>& rows, const std::string& title);

}  // namespace stmc::evaluator
