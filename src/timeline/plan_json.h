// Plan <-> JSON in exactly the golden schema (golden README §2 "Plan object"): keys id, source,
// overlap_frames, overlap_left, overlap_right, extend, uncond, max_t, original, extended,
// original_bp_timeline, bp_timeline, bp_info, bp_trans_info, bp_trans_info_lerp,
// trans_intervals, all_intervals, texts, lengths, n_uncond, tie, and for ties tie_sites and
// alternatives. Body-part maps are keyed by name in BODY_PARTS_LST order. A plan whose long
// texts were cut (PlanOptions::max_text_frames) also has max_text_frames and text_source.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stmc/plan.h"

namespace stmc::timeline {

// Key order as in the golden files (ordered_json). Alternatives' plans carry only the core keys.
nlohmann::ordered_json plan_to_json(const Plan& plan);
// Accepts golden plans, sampling_cases.json plans (no id; tie_sites[].chosen) and our own output;
// tie_sites[].chosen_seed1234 is read as `chosen` when `chosen` is absent. Unknown keys are
// ignored. Throws Error(kFormat) naming the key.
Plan plan_from_json(const nlohmann::json& j);

// "[\n<plan>,\n<plan>\n]\n": one compact plan per line.
std::string plans_to_json_text(const std::vector<Plan>& plans);

}  // namespace stmc::timeline
