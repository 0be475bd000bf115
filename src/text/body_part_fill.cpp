#include "text/body_part_fill.h"

#include <cstdio>

namespace stmc::text {

std::string describe_prediction(const BodyPartPrediction& p) {
  std::string s;
  for (int i = 0; i < kNumBodyParts; ++i) {
    if (!has_body_part(p.parts, static_cast<BodyPart>(i))) continue;
    char buf[32];
    std::snprintf(buf, sizeof buf, " (p=%.2f)", static_cast<double>(p.prob[i]));
    if (!s.empty()) s += ", ";
    s += std::string(kBodyPartNames[i]) + buf;
  }
  return s;
}

std::vector<std::string> fill_missing_body_parts(Timeline& timeline,
                                                 const BodyPartPredictor& predictor) {
  std::vector<std::string> notes;
  for (size_t i = 0; i < timeline.intervals.size(); ++i) {
    auto& iv = timeline.intervals[i];
    if (iv.bodyparts != 0) continue;
    const BodyPartPrediction p = predictor.predict(iv.text);
    iv.bodyparts = p.parts;
    std::string where = !iv.location.empty() ? iv.location
                        : iv.line > 0        ? "line " + std::to_string(iv.line)
                                             : "interval " + std::to_string(i + 1);
    notes.push_back(where + ": '" + iv.text + "' -> " + describe_prediction(p));
  }
  return notes;
}

}  // namespace stmc::text
