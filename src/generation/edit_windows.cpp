// Edit windows of a request (include/stmc/engine.h parse_edit_windows), torch-free: the CLI's
// --regenerate and the API's options.regenerate read them here.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "generation/request_text.h"
#include "stmc/engine.h"
#include "stmc/error.h"

namespace stmc {

namespace {

// A non-negative decimal number of seconds, all of `s`.
bool parse_seconds(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool parse_index(const std::string& s, int* out) {
  if (s.empty() || s.size() > 6 || !std::all_of(s.begin(), s.end(), ::isdigit)) return false;
  *out = std::atoi(s.c_str());
  return true;
}

}  // namespace

std::vector<EditWindow> parse_edit_windows(const std::string& spec, const Timeline& timeline,
                                           const std::string& field) {
  std::vector<EditWindow> out;
  size_t pos = 0;
  int item = 0;
  while (pos <= spec.size()) {
    size_t comma = spec.find(',', pos);
    if (comma == std::string::npos) comma = spec.size();
    std::string tok = spec.substr(pos, comma - pos);
    tok.erase(0, tok.find_first_not_of(" \t"));
    tok.erase(tok.find_last_not_of(" \t") + 1);
    const std::string at = "item " + std::to_string(item + 1) + " '" + tok + "': ";
    const size_t colon = tok.find(':');
    const size_t dash = tok.find('-', 1);
    if (colon != std::string::npos) {
      int track = 0, k = 0;
      if (!parse_index(tok.substr(0, colon), &track) || !parse_index(tok.substr(colon + 1), &k))
        throw OptionError(field, at + "expected TRACK:INTERVAL, two 0-based indices, e.g. 1:0");
      std::vector<const TimelineInterval*> on_track;
      for (const auto& iv : timeline.intervals)
        if (iv.track == track) on_track.push_back(&iv);
      if (on_track.empty())
        throw OptionError(field, at + "the timeline has no track " + std::to_string(track) +
                                     " (tracks 0.." +
                                     std::to_string(std::max(timeline.n_tracks(), 1) - 1) + ")");
      std::stable_sort(on_track.begin(), on_track.end(),
                       [](const auto* a, const auto* b) { return a->start < b->start; });
      if (k >= static_cast<int>(on_track.size()))
        throw OptionError(field, at + "track " + std::to_string(track) + " has " +
                                     std::to_string(on_track.size()) +
                                     " interval(s) (0-based, in time order)");
      out.push_back({on_track[k]->start, on_track[k]->end});
    } else if (dash != std::string::npos) {
      EditWindow w;
      if (!parse_seconds(tok.substr(0, dash), &w.start) ||
          !parse_seconds(tok.substr(dash + 1), &w.end))
        throw OptionError(field, at + "expected START-END in seconds, e.g. 2.5-4.0");
      if (!(w.start < w.end)) throw OptionError(field, at + "the start must be before the end");
      out.push_back(w);
    } else {
      throw OptionError(
          field, at + "expected START-END (seconds, e.g. 2.5-4.0) or TRACK:INTERVAL (e.g. 1:0)");
    }
    pos = comma + 1;
    ++item;
  }
  return out;
}

std::vector<FrameSpan> edit_spans(const GenerateOptions& o, const Timeline& tl, int max_t,
                                  double fps) {
  if (o.edit_base == nullptr) {
    if (!o.regenerate.empty())
      throw OptionError("regenerate", "there is no base motion to edit (edit)");
    return {};
  }
  const Motion& base = *o.edit_base;
  try {
    base.validate();
  } catch (const Error& e) {
    throw OptionError("edit", std::string("the base motion: ") + e.what());
  }
  const double t0 = generation::timeline_start(tl);
  const double duration = max_t / fps;
  if (std::abs(base.fps - fps) > 1e-9)
    throw OptionError("edit", "the base motion is at " + generation::number_text(base.fps) +
                                  " fps; the model's is " + generation::number_text(fps) +
                                  " (edit a motion stmc generated)");
  if (base.n_frames < 2)  // the features need two frames (velocities)
    throw OptionError("edit", "the base motion has " + std::to_string(base.n_frames) +
                                  " frame(s); at least 2 are needed");
  if (base.n_frames > max_t)
    throw OptionError("edit", "the base motion has " + std::to_string(base.n_frames) +
                                  " frames but the timeline only " + std::to_string(max_t) + " (" +
                                  generation::number_text(duration) +
                                  " s); edit it with a timeline at least as long");
  if (o.regenerate.empty() && base.n_frames == max_t)
    throw OptionError("regenerate",
                      "no window to regenerate (give times like 2.5-4.0 or TRACK:INTERVAL "
                      "indices)");
  std::vector<FrameSpan> spans;
  for (size_t k = 0; k < o.regenerate.size(); ++k) {
    const EditWindow& w = o.regenerate[k];
    const std::string at = "window " + std::to_string(k + 1) + " (" +
                           generation::number_text(w.start) + "-" + generation::number_text(w.end) +
                           " s): ";
    if (!std::isfinite(w.start) || !std::isfinite(w.end) || !(w.start < w.end))
      throw OptionError("regenerate", at + "the start must be a finite time before the end");
    const int s = std::max(0, static_cast<int>(std::floor((w.start - t0) * fps + 1e-9)));
    const int e = std::min(max_t, static_cast<int>(std::ceil((w.end - t0) * fps - 1e-9)));
    if (s >= e)
      throw OptionError("regenerate", at + "outside the timeline (" + generation::number_text(t0) +
                                          " to " + generation::number_text(t0 + duration) + " s)");
    spans.push_back({s, e});
  }
  if (base.n_frames < max_t) spans.push_back({base.n_frames, max_t});
  std::sort(spans.begin(), spans.end(),
            [](const FrameSpan& a, const FrameSpan& b) { return a.start < b.start; });
  std::vector<FrameSpan> merged;
  for (const FrameSpan& s : spans) {
    if (!merged.empty() && s.start <= merged.back().end)
      merged.back().end = std::max(merged.back().end, s.end);
    else
      merged.push_back(s);
  }
  return merged;
}

}  // namespace stmc
