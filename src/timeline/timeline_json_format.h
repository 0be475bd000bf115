// Our JSON timeline format (docs/timeline-format.md): tracks of intervals, optional fps,
// overlap and name; one timeline object, {"timelines": [...]}, or a top-level array.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "stmc/timeline.h"

namespace stmc::timeline {

// Errors name the JSON path, e.g. "t.json: tracks[1].intervals[0].end: ...".
std::vector<Timeline> parse_json_timelines(std::string_view content, const std::string& label);

}  // namespace stmc::timeline
