// Baseline timelines of the paper's Table 1 (spec §3 "Baselines", mtt/create_baselines.py):
// One Text and Single track (DiffCollage). Times stay in seconds, as the reference computes
// them (read_timelines with fps=None), so the files it writes are reproduced exactly.
#include <algorithm>
#include <set>

#include "stmc/error.h"
#include "stmc/timeline.h"

namespace stmc {

namespace {
constexpr double kOneTextMaxSeconds = 9.8;  // the reference caps One Text at 9.8 s (196 frames)
}

Timeline make_onetext(const Timeline& tl) {
  if (tl.intervals.empty())
    throw_invalid(tl.source + ": cannot make a One Text baseline of an empty timeline");
  std::vector<size_t> main;
  std::vector<size_t> others;
  for (size_t i = 0; i < tl.intervals.size(); ++i)
    (tl.intervals[i].track == 0 ? main : others).push_back(i);
  if (main.empty()) {  // no track 0: the first track present plays its role
    int first = tl.intervals[0].track;
    for (const auto& it : tl.intervals) first = std::min(first, it.track);
    main.clear();
    others.clear();
    for (size_t i = 0; i < tl.intervals.size(); ++i)
      (tl.intervals[i].track == first ? main : others).push_back(i);
  }
  std::stable_sort(main.begin(), main.end(), [&](size_t a, size_t b) {
    return tl.intervals[a].start < tl.intervals[b].start;
  });
  TimelineInterval one;
  double min_start = tl.intervals[0].start;
  double max_end = tl.intervals[0].end;
  for (size_t k = 0; k < main.size(); ++k) {
    one.text += (k == 0 ? "" : " and then ") + tl.intervals[main[k]].text;
  }
  for (size_t i : others) one.text += " while " + tl.intervals[i].text;
  for (const auto& it : tl.intervals) {
    one.bodyparts |= it.bodyparts;
    min_start = std::min(min_start, it.start);
    max_end = std::max(max_end, it.end);
  }
  one.start = 0.0;
  one.end = std::min(max_end - min_start, kOneTextMaxSeconds);
  one.line = tl.intervals[main[0]].line;
  one.location = tl.intervals[main[0]].location;
  Timeline out;
  out.name = tl.name;
  out.source = tl.source;
  out.fps = tl.fps;
  out.overlap = tl.overlap;
  out.intervals.push_back(std::move(one));
  return out;
}

Timeline make_singletrack(const Timeline& tl) {
  std::set<double> cuts;
  for (const auto& it : tl.intervals) {
    cuts.insert(it.start);
    cuts.insert(it.end);
  }
  Timeline out;
  out.name = tl.name;
  out.source = tl.source;
  out.fps = tl.fps;
  out.overlap = tl.overlap;
  const std::vector<double> pts(cuts.begin(), cuts.end());
  for (size_t k = 0; k + 1 < pts.size(); ++k) {
    const double l = pts[k];
    const double r = pts[k + 1];
    TimelineInterval sub;
    bool any = false;
    for (const auto& it : tl.intervals) {
      if (!(it.start <= l && r <= it.end)) continue;  // cut_unique_intervals' activity test
      sub.text += (any ? " while " : "") + it.text;
      sub.bodyparts |= it.bodyparts;
      if (!any) {
        sub.line = it.line;
        sub.location = it.location;
      }
      any = true;
    }
    if (!any) continue;  // a time gap: validate_timeline() reports it on the source timeline
    sub.start = l;
    sub.end = r;
    sub.track = 0;
    out.intervals.push_back(std::move(sub));
  }
  return out;
}

}  // namespace stmc
