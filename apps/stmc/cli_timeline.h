// Shared by the commands that generate from a timeline file (generate, render): choosing one
// timeline of a file and filling the body parts of intervals that name none, said on stderr.
#pragma once

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "stmc/body_part_autofill.h"
#include "stmc/error.h"
#include "stmc/timeline.h"

namespace stmc::app {

// The timeline `index` (0-based; -1: the only one) of the file at `path`.
inline Timeline pick_timeline(const std::string& path, int index) {
  std::vector<Timeline> timelines = read_timelines_file(path);
  if (timelines.empty()) throw_invalid(path + ": the file has no timeline");
  if (index >= static_cast<int>(timelines.size()))
    throw_invalid(path + ": --index " + std::to_string(index) + " but the file has " +
                  std::to_string(timelines.size()) + " timeline(s)");
  if (index < 0 && timelines.size() > 1)
    throw_invalid(path + " has " + std::to_string(timelines.size()) +
                  " timelines; choose one with --index N (0-based)");
  return timelines[static_cast<size_t>(std::max(index, 0))];
}

// Intervals without body parts get predicted ones (issue 4 item 8), each choice on stderr.
inline void fill_body_parts(Timeline& tl, const std::string& bodyparts_model) {
  if (!BodyPartAutofill::needed(tl)) return;
  const BodyPartAutofill fill = BodyPartAutofill::load(bodyparts_model);
  for (const auto& note : fill.fill(tl))
    std::fprintf(stderr, "body parts: %s (write them in the timeline to override)\n", note.c_str());
}

}  // namespace stmc::app
