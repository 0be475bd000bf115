// The plan of a timeline, mirroring the reference's src/stmc.py (spec §2): cut_unique_intervals,
// sinc_heuristic, create_body_parts_timeline, get_transitions_info, extend_timelines and
// process_timeline. All times are frames, half-open [start, end).
#include "stmc/plan_builder.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "stmc/error.h"
#include "timeline/timeline_messages.h"

namespace stmc {

namespace {

using timeline::quoted_text;
using timeline::seconds_str;

struct SubInterval {
  FrameSpan span;
  std::vector<int> active;  // text indices in file order
};

// cut_unique_intervals: the sorted set of all starts and ends; a text is active in [l, r) when
// start <= l and r <= end.
std::vector<SubInterval> cut_unique_intervals(const std::vector<PlanText>& texts) {
  std::set<int> cuts;
  for (const auto& t : texts) {
    cuts.insert(t.start);
    cuts.insert(t.end);
  }
  const std::vector<int> pts(cuts.begin(), cuts.end());
  std::vector<SubInterval> subs;
  for (size_t k = 0; k + 1 < pts.size(); ++k) {
    SubInterval sub{{pts[k], pts[k + 1]}, {}};
    for (size_t i = 0; i < texts.size(); ++i) {
      if (texts[i].start <= sub.span.start && sub.span.end <= texts[i].end) {
        sub.active.push_back(static_cast<int>(i));
      }
    }
    subs.push_back(std::move(sub));
  }
  return subs;
}

// Long texts cut into pieces (PlanOptions::max_text_frames): the pieces in input order, the
// input index of each, and the frames where a text was cut (not an input boundary).
struct TextPieces {
  std::vector<PlanText> texts;
  std::vector<int> source;
  std::set<int> cuts;
  bool any_cut = false;
};

// A text of n > max frames becomes ceil(n / max) consecutive pieces whose lengths differ by at
// most one frame; the others stay as they are.
TextPieces cut_long_texts(const std::vector<PlanText>& texts, int max_frames) {
  TextPieces out;
  for (size_t i = 0; i < texts.size(); ++i) {
    const PlanText& t = texts[i];
    const long long n = t.end - t.start;
    const long long k = max_frames > 0 && n > max_frames ? (n + max_frames - 1) / max_frames : 1;
    for (long long j = 0; j < k; ++j) {
      PlanText piece = t;
      piece.start = t.start + static_cast<int>(j * n / k);
      piece.end = t.start + static_cast<int>((j + 1) * n / k);
      if (j > 0) out.cuts.insert(piece.start);
      out.texts.push_back(std::move(piece));
      out.source.push_back(static_cast<int>(i));
    }
    out.any_cut = out.any_cut || k > 1;
  }
  // A cut that is also an input boundary is an ordinary transition point.
  for (const PlanText& t : texts) {
    out.cuts.erase(t.start);
    out.cuts.erase(t.end);
  }
  return out;
}

class Builder {
 public:
  Builder(const TextPieces& pieces, const PlanOptions& options, const Timeline* origin)
      : texts_(pieces.texts), pieces_(pieces), options_(options), origin_(origin) {}

  // `ties` is consulted where the reference shuffles, unless `forced` gives the base of each
  // tie site (alternatives enumeration, no randomness).
  Plan build(TieBreaker* ties, const std::vector<int>* forced) {
    Plan plan;
    const double fps = origin_ ? origin_->fps : kDefaultFps;
    const int l = overlap_frames(options_.overlap_s, fps);
    plan.overlap_frames = l;
    plan.overlap_left = l / 2;
    plan.overlap_right = l - l / 2;
    plan.extend = options_.extend;
    plan.uncond = options_.uncond;
    plan.original = texts_;
    for (const auto& t : texts_) plan.max_t = std::max(plan.max_t, t.end);

    assign_body_parts(plan, ties, forced);
    transitions(plan);
    extend(plan);

    const int n_texts = static_cast<int>(texts_.size());
    plan.all_intervals = plan.extended;
    for (const auto& t : texts_) plan.texts.push_back(t.text);
    if (plan.uncond) {
      plan.n_uncond = static_cast<int>(plan.trans_intervals.size());
      plan.all_intervals.insert(plan.all_intervals.end(), plan.trans_intervals.begin(),
                                plan.trans_intervals.end());
      plan.texts.resize(static_cast<size_t>(n_texts + plan.n_uncond));
    }
    for (const auto& s : plan.all_intervals) plan.lengths.push_back(s.length());
    if (pieces_.any_cut) {
      plan.max_text_frames = options_.max_text_frames;
      plan.text_source = pieces_.source;
    }
    plan.tie = !plan.tie_sites.empty();
    return plan;
  }

 private:
  int n_parts(int text) const {
    return count_body_parts(texts_[static_cast<size_t>(text)].bodyparts);
  }

  void stable_sort_by_parts(std::vector<int>& v) const {
    std::stable_sort(v.begin(), v.end(), [&](int a, int b) { return n_parts(a) > n_parts(b); });
  }

  // sinc_heuristic per sub-interval, then create_body_parts_timeline (merge runs of a text).
  void assign_body_parts(Plan& plan, TieBreaker* ties, const std::vector<int>* forced) {
    const std::vector<SubInterval> subs = cut_unique_intervals(texts_);
    for (size_t k = 0; k < subs.size(); ++k) {
      const SubInterval& sub = subs[k];
      if (sub.active.empty()) {
        throw_invalid(prefix() + "no interval covers frames " + std::to_string(sub.span.start) +
                      " to " + std::to_string(sub.span.end) +
                      "; every moment needs at least one text");
      }
      std::vector<int> legs;
      for (int i : sub.active) {
        if (has_body_part(texts_[static_cast<size_t>(i)].bodyparts, BodyPart::kLegs))
          legs.push_back(i);
      }
      int base = 0;
      if (legs.size() == 1) {
        base = legs[0];
      } else {
        const bool legs_branch = legs.size() > 1;
        std::vector<int> list = legs_branch ? legs : sub.active;
        int top = 0;
        for (int i : list) top = std::max(top, n_parts(i));
        std::vector<int> candidates;
        for (int i : list) {
          if (n_parts(i) == top) candidates.push_back(i);
        }
        if (forced == nullptr && list.size() >= 2) ties->shuffle(list);
        stable_sort_by_parts(list);
        base = list[0];
        if (candidates.size() >= 2) {
          const size_t site = plan.tie_sites.size();
          if (forced != nullptr) {
            if (site >= forced->size()) throw_internal("plan: fewer forced bases than tie sites");
            base = (*forced)[site];
          }
          if (std::find(candidates.begin(), candidates.end(), base) == candidates.end()) {
            throw_internal("plan: the tie breaker chose a text that is not a tied candidate");
          }
          plan.tie_sites.push_back(
              TieSite{sub.span, static_cast<int>(k), legs_branch, candidates, base});
        }
      }
      std::vector<int> others;
      for (int i : sub.active) {
        if (i != base) others.push_back(i);
      }
      stable_sort_by_parts(others);
      std::array<int, kNumBodyParts> owner;
      owner.fill(base);
      for (int o : others) {  // later (and smaller) texts win conflicts
        for (int bp = 0; bp < kNumBodyParts; ++bp) {
          if (has_body_part(texts_[static_cast<size_t>(o)].bodyparts, static_cast<BodyPart>(bp)))
            owner[bp] = o;
        }
      }
      for (int bp = 0; bp < kNumBodyParts; ++bp) {
        auto& tl = plan.original_bp_timeline[bp];
        if (!tl.empty() && tl.back().text_index == owner[bp] &&
            tl.back().span.end == sub.span.start) {
          tl.back().span.end = sub.span.end;
        } else {
          tl.push_back(BpSegment{owner[bp], sub.span});
        }
      }
    }
  }

  // get_transitions_info: one window per interior boundary x of the original texts, for the
  // body parts whose text changes at x. A cut of a long text where its text drives no body part
  // (others hold them all there) needs no transition and gets none.
  void transitions(Plan& plan) {
    std::set<int> pts_set;
    for (const auto& t : texts_) {
      pts_set.insert(t.start);
      pts_set.insert(t.end);
    }
    std::vector<int> pts(pts_set.begin(), pts_set.end());
    if (pts.size() < 2) return;
    pts = std::vector<int>(pts.begin() + 1, pts.end() - 1);
    const int n_texts = static_cast<int>(texts_.size());
    for (size_t idx = 0; idx < pts.size(); ++idx) {
      const int x = pts[idx];
      const int trans_index = n_texts + static_cast<int>(plan.trans_intervals.size());
      const FrameSpan window{std::max(x - plan.overlap_left, 0),
                             std::min(x + plan.overlap_right, plan.max_t)};
      bool any = false;
      for (int bp = 0; bp < kNumBodyParts; ++bp) {
        const auto& tl = plan.original_bp_timeline[bp];
        const bool changes = std::any_of(tl.begin(), tl.end(),
                                         [&](const BpSegment& s) { return s.span.start == x; });
        if (!changes) continue;
        any = true;
        plan.bp_trans_info_lerp[bp].push_back(
            CropInfo{trans_index, window, FrameSpan{0, window.end - window.start}});
      }
      if (!any && pieces_.cuts.count(x) != 0) continue;
      if (!any) no_change_error(plan, x);
      plan.trans_intervals.push_back(window);
    }
    if (plan.uncond) {
      plan.bp_trans_info = plan.bp_trans_info_lerp;
    } else {
      plan.trans_intervals.clear();
    }
  }

  // extend_timelines: texts and body-part runs grow by l//2 on the left and l - l//2 on the
  // right, clamped to [0, max_t]; bp_info crops are relative to the extended text.
  void extend(Plan& plan) {
    const auto ext = [&](FrameSpan s) {
      if (!plan.extend) return s;
      return FrameSpan{std::max(s.start - plan.overlap_left, 0),
                       std::min(s.end + plan.overlap_right, plan.max_t)};
    };
    for (const auto& t : texts_) plan.extended.push_back(ext(FrameSpan{t.start, t.end}));
    for (int bp = 0; bp < kNumBodyParts; ++bp) {
      for (const BpSegment& seg : plan.original_bp_timeline[bp]) {
        const FrameSpan out = ext(seg.span);
        plan.bp_timeline[bp].push_back(BpSegment{seg.text_index, out});
        const int base = plan.extended[static_cast<size_t>(seg.text_index)].start;
        plan.bp_info[bp].push_back(
            CropInfo{seg.text_index, out, FrameSpan{out.start - base, out.end - base}});
      }
    }
  }

  std::string prefix() const {
    return origin_ ? timeline::where_timeline(*origin_) : std::string();
  }

  // Messages name the input interval a text (or piece of a long text) comes from.
  std::string where_text(size_t piece) const {
    const size_t i = static_cast<size_t>(pieces_.source[piece]);
    if (origin_ && i < origin_->intervals.size()) return timeline::where(*origin_, i) + ": ";
    return prefix() + "text " + std::to_string(i) + ": ";
  }

  double text_seconds(size_t piece, bool start) const {
    const size_t i = static_cast<size_t>(pieces_.source[piece]);
    const int frame = start ? texts_[piece].start : texts_[piece].end;
    if (origin_ && i < origin_->intervals.size() && pieces_.cuts.count(frame) == 0) {
      return start ? origin_->intervals[i].start : origin_->intervals[i].end;
    }
    return frame / (origin_ ? origin_->fps : kDefaultFps);
  }

  // The reference asserts in get_transitions_info: a boundary where no body part changes text.
  [[noreturn]] void no_change_error(const Plan& plan, int x) const {
    for (size_t i = 0; i < texts_.size(); ++i) {
      const PlanText& t = texts_[i];
      if (t.start != x && t.end != x) continue;
      const bool at_start = t.start == x;
      std::string why;
      if (t.start == t.end) {
        why =
            "it is shorter than one frame once converted to frames (int(20 * seconds)), so it "
            "never "
            "drives any body part; make it at least " +
            seconds_str(1.0 / kDefaultFps) +
            " s long, or align it with another interval's boundary";
      } else if (t.bodyparts == 0) {
        why =
            "it has no body parts, and as it is not the base of its time span it drives none; "
            "give it a body part (# legs, # left arm, ...)";
      } else {
        std::string owners;
        for (int bp = 0; bp < kNumBodyParts; ++bp) {
          if (!has_body_part(t.bodyparts, static_cast<BodyPart>(bp))) continue;
          for (const BpSegment& s : plan.original_bp_timeline[bp]) {
            if (s.span.start <= x && x < s.span.end && s.text_index != static_cast<int>(i)) {
              owners += std::string(owners.empty() ? "" : ", ") + std::string(kBodyPartNames[bp]) +
                        " by " + quoted_text(texts_[static_cast<size_t>(s.text_index)].text);
            }
          }
        }
        why = "all its body parts are taken by other texts there (" + owners +
              "); give it a body part that is free, or shorten the overlapping texts";
      }
      throw_invalid(where_text(i) + quoted_text(t.text) + (at_start ? " starts" : " ends") +
                    " at frame " + std::to_string(x) + " (" +
                    seconds_str(text_seconds(i, at_start)) +
                    " s) but no body part changes text there: " + why +
                    ". Every interval boundary must hand over at least one body part "
                    "(the reference fails with an AssertionError here)");
    }
    throw_invalid(prefix() + "no body part changes text at frame " + std::to_string(x));
  }

  const std::vector<PlanText>& texts_;
  const TextPieces& pieces_;
  const PlanOptions& options_;
  const Timeline* origin_;
};

// Cartesian product of the tie sites' candidates, in lexicographic order, capped.
std::vector<std::vector<int>> tie_outcomes(const std::vector<TieSite>& sites, int cap) {
  std::vector<std::vector<int>> out;
  std::vector<size_t> pos(sites.size(), 0);
  while (static_cast<int>(out.size()) < cap) {
    std::vector<int> bases;
    for (size_t s = 0; s < sites.size(); ++s) bases.push_back(sites[s].candidates[pos[s]]);
    out.push_back(std::move(bases));
    size_t s = sites.size();
    while (s > 0) {
      --s;
      if (++pos[s] < sites[s].candidates.size()) break;
      pos[s] = 0;
      if (s == 0) return out;
    }
    if (sites.empty()) return out;
  }
  return out;
}

}  // namespace

int overlap_frames(double overlap_s, double fps) {
  if (!(std::isfinite(overlap_s) && overlap_s >= 0.0 && overlap_s <= kMaxOverlapSeconds)) {
    throw_invalid("overlap " + seconds_str(overlap_s) + " s is not in [0, " +
                  seconds_str(kMaxOverlapSeconds) + "] seconds; the reference's default is 0.5");
  }
  return static_cast<int>(fps * overlap_s);  // int(fps * overlap_s), truncation like Python
}

int max_text_frames(double fps, int overlap_frames, int crop_capacity, double max_text_s) {
  if (!(std::isfinite(max_text_s) && max_text_s > 0.0 && max_text_s <= kMaxTimelineSeconds)) {
    throw_invalid("the longest text crop " + seconds_str(max_text_s) + " s is not in (0, " +
                  seconds_str(kMaxTimelineSeconds) + "] seconds");
  }
  int frames = std::max(static_cast<int>(fps * max_text_s), 1);
  if (crop_capacity > 0) {
    const int room = crop_capacity - std::max(overlap_frames, 0);
    if (room < 1) {
      throw_invalid("the model's positional table holds " + std::to_string(crop_capacity) +
                    " frames per crop, not even one frame with the " +
                    std::to_string(overlap_frames) + "-frame overlap; use a smaller --overlap");
    }
    frames = std::min(frames, room);
  }
  return frames;
}

Plan build_plan_from_frames(const std::vector<PlanText>& texts, const PlanOptions& options,
                            TieBreaker& ties, const Timeline* origin) {
  if (texts.empty()) throw_invalid("the timeline has no intervals");
  for (size_t i = 0; i < texts.size(); ++i) {
    if (texts[i].start < 0 || texts[i].start > texts[i].end) {
      throw_invalid("text " + std::to_string(i) + ": frames [" + std::to_string(texts[i].start) +
                    ", " + std::to_string(texts[i].end) + ") are not 0 <= start <= end");
    }
  }
  if (options.max_text_frames < 0) throw_invalid("max_text_frames must be >= 0 (0: no limit)");
  const TextPieces pieces = cut_long_texts(texts, options.max_text_frames);
  Builder builder(pieces, options, origin);
  Plan plan = builder.build(&ties, nullptr);
  if (plan.tie && options.enumerate_alternatives) {
    for (auto& bases : tie_outcomes(plan.tie_sites, std::max(options.max_alternatives, 1))) {
      Plan alt;
      try {
        alt = builder.build(nullptr, &bases);
      } catch (const Error&) {
        continue;  // an outcome the reference itself would fail on: not a valid alternative
      }
      alt.tie = false;
      alt.tie_sites.clear();
      plan.alternatives.push_back(PlanAlternative{std::move(bases), std::move(alt)});
    }
  }
  return plan;
}

Plan build_plan(const Timeline& timeline, const PlanOptions& options, TieBreaker& ties) {
  validate_timeline(timeline);
  return build_plan_from_frames(timeline_frame_texts(timeline), options, ties, &timeline);
}

std::vector<Plan> build_plans(const std::vector<Timeline>& timelines, const PlanOptions& options,
                              TieBreaker& ties) {
  if (timelines.empty()) {
    throw_invalid(
        "no timelines: the file is empty; write one interval per line, "
        "`text # start_seconds # end_seconds # body part [# body part ...]`");
  }
  std::vector<Plan> plans;
  plans.reserve(timelines.size());
  for (size_t i = 0; i < timelines.size(); ++i) {
    Plan p = build_plan(timelines[i], options, ties);
    p.id = static_cast<int>(i);
    p.source = timelines[i].source;
    plans.push_back(std::move(p));
  }
  return plans;
}

}  // namespace stmc
