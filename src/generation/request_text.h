// Small pieces the request rules of src/generation/ share, and the engine's constraint
// resolver with them: how a message prints a number, and where a timeline's time 0 is.
#pragma once

#include <algorithm>
#include <cstdio>
#include <string>

#include "stmc/engine.h"
#include "stmc/timeline.h"

namespace stmc::generation {

// A number as printf's %g prints it ("2.5", "60", "1e-09"), for messages.
inline std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// The earliest interval start, in seconds (0 without intervals): frame 0 of the timeline's plan
// (timeline_frame_texts shifts the minimum start to 0).
inline double timeline_start(const Timeline& tl) {
  double t0 = 0;
  for (size_t i = 0; i < tl.intervals.size(); ++i)
    t0 = i == 0 ? tl.intervals[i].start : std::min(t0, tl.intervals[i].start);
  return t0;
}

// GenerateOptions::seeds: none, or one per timeline of the request (`n` of them, named `what`
// in the message: "timelines", or "plans" for Engine::sample).
inline void check_seed_count(const GenerateOptions& options, size_t n, const char* what) {
  if (!options.seeds.empty() && options.seeds.size() != n)
    throw OptionError("seeds", "gives " + std::to_string(options.seeds.size()) + " seeds for " +
                                   std::to_string(n) + " " + what + " (one per timeline, or none)");
}

}  // namespace stmc::generation
