// The `stmc generate` hook of issue 4 item 8: intervals that name no body parts get the
// predictor's parts, and each choice is reported so the user sees it and can override it by
// writing the parts in the timeline. `stmc plan` does not call this (the reference's semantics:
// an interval without parts is rejected by build_plan()).
#pragma once

#include <string>
#include <vector>

#include "stmc/timeline.h"
#include "text/body_part_predictor.h"

namespace stmc::text {

// Sets `bodyparts` of every interval whose set is empty; leaves the others untouched. Returns
// one note per filled interval, e.g.
//   "walk.txt:2: 'wave with the left hand' -> left arm (p=0.97)"
// (the interval's location, else "line N" / "interval N"; the parts with their probabilities).
std::vector<std::string> fill_missing_body_parts(Timeline& timeline,
                                                 const BodyPartPredictor& predictor);

// "left arm (p=0.97), legs (p=0.88)": the parts of a prediction with their probabilities.
std::string describe_prediction(const BodyPartPrediction& p);

}  // namespace stmc::text
