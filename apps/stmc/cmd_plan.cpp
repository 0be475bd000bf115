// `stmc plan FILE`: the reference's process_timeline output (the batch of crops and how they are
// stitched) for every timeline in FILE, as a JSON array of plans (golden schema).
#include <cstdio>
#include <optional>
#include <string>

#include "command.h"
#include "core/py_text.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"
#include "stmc/timeline.h"
#include "timeline/plan_json.h"

namespace {

struct PlanArgs {
  std::string file;
  std::optional<double> overlap;
  bool sinc = false;
  int64_t seed = 1234;
  std::string tie_rule = "python";
  double max_text_s = stmc::kMaxTextSeconds;  // 0: never cut a text (the reference)
};

int run_plan(const PlanArgs& a) {
  using namespace stmc;
  const std::vector<Timeline> timelines = read_timelines_file(a.file);
  if (timelines.empty()) {
    throw_invalid(a.file +
                  ": the file has no timelines; write one interval per line, "
                  "`text # start_seconds # end_seconds # body part [# body part ...]`");
  }
  const TieRule rule = a.tie_rule == "lowest-index" ? TieRule::kLowestIndex : TieRule::kPython;
  const std::unique_ptr<TieBreaker> ties = make_tie_breaker(rule, a.seed);
  std::vector<Plan> plans;
  for (size_t i = 0; i < timelines.size(); ++i) {
    // --overlap wins; else the timeline's own "overlap" (JSON); else the reference default.
    const double overlap =
        a.overlap ? *a.overlap : timelines[i].overlap.value_or(kDefaultOverlapSeconds);
    PlanOptions opt = a.sinc ? PlanOptions::sinc(overlap) : PlanOptions::stmc(overlap);
    // Texts longer than --max-text are cut into pieces, as `stmc generate` does.
    if (a.max_text_s > 0) {
      const double fps = timelines[i].fps;
      opt.max_text_frames = max_text_frames(fps, overlap_frames(overlap, fps), 0, a.max_text_s);
    }
    Plan p = build_plan(timelines[i], opt, *ties);
    p.id = static_cast<int>(i);
    p.source = a.file;
    plans.push_back(std::move(p));
  }
  const std::string out = timeline::plans_to_json_text(plans);
  std::fwrite(out.data(), 1, out.size(), stdout);
  return std::fflush(stdout) == 0 ? 0 : 1;
}

STMC_REGISTER_COMMAND(
    "plan",
    "Print the plan (crops, body-part stitching, transitions) of each timeline in FILE as JSON",
    [](CLI::App* sub) {
      auto a = std::make_shared<PlanArgs>();
      sub->add_option("file", a->file, "timeline file (reference text format or JSON)")->required();
      sub->add_option("--overlap", a->overlap,
                      "transition overlap in seconds (default: the file's, else 0.5)");
      sub->add_flag("--sinc", a->sinc, "SINC mode: no extension, no transition crops");
      sub->add_option("--seed", a->seed,
                      "seed of the Python-compatible tie breaker (default 1234)");
      sub->add_option("--max-text", a->max_text_s,
                      "cut a text longer than this many seconds into overlapping pieces of the "
                      "same text, as generate does (default 10, the models' training length; "
                      "0: never, the reference's plan)");
      sub->add_option("--tie-rule", a->tie_rule, "python (random.shuffle, seeded) or lowest-index")
          ->check(CLI::IsMember({"python", "lowest-index"}));
      return [a] {
        if (a->overlap && !(*a->overlap >= 0.0 && *a->overlap <= stmc::kMaxOverlapSeconds)) {
          stmc::throw_invalid("--overlap " + std::to_string(*a->overlap) +
                              ": must be within [0, 5] seconds");
        }
        if (!(a->max_text_s >= 0.0 && a->max_text_s <= stmc::kMaxTimelineSeconds)) {
          stmc::throw_invalid("--max-text " + std::to_string(a->max_text_s) +
                              ": must be within [0, 600] seconds (0: never cut)");
        }
        return run_plan(*a);
      };
    });

}  // namespace
