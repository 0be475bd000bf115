// The reference's timeline text format (spec §1, read_timelines in src/stmc.py) and its writer
// format (mtt/create_baselines.py).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "stmc/timeline.h"

namespace stmc::timeline {

// Universal newlines (\n, \r\n, \r), timelines separated by empty lines, fields split on '#'
// and stripped. Tracks are assigned with assign_tracks_greedy().
std::vector<Timeline> parse_text_timelines(std::string_view content, const std::string& label);

// The error message for an unknown body-part name (shared with the JSON reader).
std::string unknown_body_part_message(const std::string& name);

}  // namespace stmc::timeline
