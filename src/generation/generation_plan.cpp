// The plans of a generation request (include/stmc/engine.h plan_generation), torch-free: what
// Engine::generate samples and what the server checks a job with before queuing it.
#include <memory>

#include "generation/request_text.h"
#include "stmc/engine.h"
#include "stmc/plan_builder.h"

namespace stmc {

std::vector<Plan> plan_generation(const std::vector<Timeline>& timelines,
                                  const GenerateOptions& options, const GenerationLimits& limits,
                                  bool enumerate_alternatives) {
  validate_generate_options(options, limits);
  if (timelines.empty()) throw_invalid("no timeline to generate");
  if (options.edit_base != nullptr && timelines.size() != 1)
    throw OptionError("edit", "edit one timeline at a time");
  const bool sinc =
      options.mode == GenerationMode::kSinc || options.mode == GenerationMode::kSincLerp;
  generation::check_seed_count(options, timelines.size(), "timelines");
  // Ties: Python's stream seeded with the seed, continued across the timelines; with per-timeline
  // seeds, a stream per timeline, as when each is planned alone.
  auto ties = std::make_unique<PythonTieBreaker>(static_cast<int64_t>(options.seed));
  std::vector<Plan> plans;
  for (const Timeline& written : timelines) {
    if (!options.seeds.empty())
      ties = std::make_unique<PythonTieBreaker>(static_cast<int64_t>(options.seeds[plans.size()]));
    // The timeline as written first, so that messages name its intervals, not the baseline's.
    validate_timeline(written);
    const Timeline tl = options.mode == GenerationMode::kOneText       ? make_onetext(written)
                        : options.mode == GenerationMode::kSingleTrack ? make_singletrack(written)
                                                                       : written;
    const double overlap =
        options.overlap_s.value_or(written.overlap.value_or(kDefaultOverlapSeconds));
    PlanOptions po = sinc ? PlanOptions::sinc(overlap) : PlanOptions::stmc(overlap);
    po.enumerate_alternatives = enumerate_alternatives;
    // Long texts: pieces that fit the models' training length and the positional table.
    po.max_text_frames =
        max_text_frames(tl.fps, overlap_frames(overlap, tl.fps), limits.crop_capacity);
    plans.push_back(build_plan(tl, po, *ties));
    plans.back().timeline = std::make_shared<const Timeline>(written);
    // The edit's and the constraints' rules, before any model work (a server: before queuing).
    check_constraints(written, plans.back().max_t, limits.fps, options,
                      edit_spans(options, written, plans.back().max_t, limits.fps));
  }
  return plans;
}

}  // namespace stmc
