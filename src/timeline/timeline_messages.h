// Shared wording for timeline and plan messages: where an interval came from, seconds printed
// the way users wrote them.
#pragma once

#include <string>

#include "stmc/timeline.h"

namespace stmc::timeline {

// "walk.txt:3" / "walk.json: tracks[0].intervals[1]" / "walk.txt: interval 2".
std::string where(const Timeline& timeline, size_t interval_index);
// "where: " prefix for a timeline-level message ("walk.txt: " or "walk.txt: timeline 2: ").
std::string where_timeline(const Timeline& timeline);
// Seconds, rounded to the microsecond, printed like Python's str(float): "2.0", "0.47".
std::string seconds_str(double seconds);
// The text, quoted and cut to 40 characters for messages.
std::string quoted_text(const std::string& text);

}  // namespace stmc::timeline
