#include "probe/probe_suite.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "probe/motion_measures.h"

namespace stmc::probe {

ProbeCheck check_at_least(std::string measure, double value, double threshold) {
  return {std::move(measure), value, ">=", threshold, value >= threshold};
}
ProbeCheck check_at_most(std::string measure, double value, double threshold) {
  return {std::move(measure), value, "<=", threshold, value <= threshold};
}

namespace {

// Thresholds are physical, not fitted to a model (docs/probes.md gives the reasoning and the
// values measured on held-out motion capture).
constexpr int kMinAlternations = 4;      // feet swap the lead (~2 per stride) in 6 s
constexpr double kRunOverWalk = 1.25;    // run speed / walk speed
constexpr double kTurnDeg = 45.0;        // heading change of a turn
constexpr double kTurnMaxDeg = 360.0;    // ... and at most one revolution: a turn, not a spin
constexpr double kLowFraction = 0.1;     // ... for the arm that should stay down (at most)
constexpr int kWaveReversals = 3;        // side-to-side reversals of the waving wrist in 6 s
constexpr double kBowDrop = 0.15;        // m the head drops
constexpr double kBowReturn = 0.10;      // m it may still be down at the end
constexpr double kIdleExcursion = 0.30;  // m the pelvis may wander
constexpr double kPickHeight = 0.35;     // m: a wrist this close to the floor
constexpr int kAirborneFrames = 2;       // frames with both feet off the floor
constexpr double kJumpRise = 0.08;       // m the pelvis rises

std::vector<ProbeCheck> walk_checks(const Motion& m, Range r, double sign) {
  std::vector<ProbeCheck> c;
  if (sign > 0)
    c.push_back(check_at_least("forward speed (m/s)", forward_speed(m, r), kWalkSpeed));
  else
    c.push_back(check_at_most("forward speed (m/s)", forward_speed(m, r), -kBackwardsSpeed));
  c.push_back(check_at_least("feet alternations", foot_alternations(m, r), kMinAlternations));
  return c;
}

std::vector<ProbeCheck> wave_checks(const Motion& m, Range r, bool right, int min_reversals) {
  const int wrist = right ? kRightWrist : kLeftWrist, sh = right ? kRightShoulder : kLeftShoulder;
  const int ow = right ? kLeftWrist : kRightWrist, osh = right ? kLeftShoulder : kRightShoulder;
  const std::string side = right ? "right" : "left", other = right ? "left" : "right";
  return {check_at_least(side + " wrist above shoulder (frac)", fraction_above(m, r, wrist, sh),
                         kRaisedFraction),
          check_at_least(side + " wrist side-to-side reversals", lateral_reversals(m, r, wrist, sh),
                         min_reversals),
          check_at_most(other + " wrist above shoulder (frac)", fraction_above(m, r, ow, osh),
                        kLowFraction)};
}

std::vector<ProbeCheck> raise_checks(const Motion& m, bool left, bool right) {
  const Range r = whole(m);
  std::vector<ProbeCheck> c;
  const double fl = fraction_above(m, r, kLeftWrist, kLeftShoulder);
  const double fr = fraction_above(m, r, kRightWrist, kRightShoulder);
  if (left)
    c.push_back(check_at_least("left wrist above shoulder (frac)", fl, kRaisedFraction));
  else
    c.push_back(check_at_most("left wrist above shoulder (frac)", fl, kLowFraction));
  if (right)
    c.push_back(check_at_least("right wrist above shoulder (frac)", fr, kRaisedFraction));
  else
    c.push_back(check_at_most("right wrist above shoulder (frac)", fr, kLowFraction));
  return c;
}

std::vector<ProbeCheck> turn_checks(const Motion& m, double sign) {
  const double h = heading_change_deg(m, whole(m));
  return {sign > 0 ? check_at_least("heading change (deg, + = left)", h, kTurnDeg)
                   : check_at_most("heading change (deg, + = left)", h, -kTurnDeg),
          check_at_most("heading change, absolute (deg)", std::abs(h), kTurnMaxDeg)};
}

std::vector<ProbeCheck> jump_checks(const Motion& m) {
  return {check_at_least("frames with both feet off the floor", airborne_frames(m, whole(m)),
                         kAirborneFrames),
          check_at_least("pelvis rise (m)", pelvis_rise(m, whole(m)), kJumpRise)};
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The issue-26 probes, keyed by the caption action whose source clips they also judge.
std::vector<std::pair<std::string, ProbeSpec>> new_action_specs() {
  std::vector<std::pair<std::string, ProbeSpec>> v;
  auto add = [&](const char* action, const char* name, const char* timeline, auto judge) {
    ProbeSpec s{name, timeline, false, judge};
    s.new_action = true;
    v.emplace_back(action, std::move(s));
  };
  add("jump", "jump (both feet 10 cm up)", "jump forward # 0 # 3 # legs # spine\n",
      [](const Motion& m) {
        return std::vector<ProbeCheck>{check_at_least(
            "frames with both feet >= 10 cm up", airborne_frames(m, whole(m), kJumpClearance), 1)};
      });
  add("kick", "kick", "high kick with the right foot # 0 # 3 # legs\n", [](const Motion& m) {
    return std::vector<ProbeCheck>{check_at_least(
        "foot above the other knee (m)", foot_above_other_knee(m, whole(m)), kKickAboveKnee)};
  });
  add("punch", "punch", "punch with the right hand # 0 # 3 # right arm\n", [](const Motion& m) {
    const Reach r = forward_reach(m, whole(m));
    return std::vector<ProbeCheck>{
        check_at_least("wrist ahead of its shoulder, peak (m)", r.peak, kPunchReach),
        check_at_least("wrist back from the peak by the end (m)", r.peak - r.final, kPunchBack)};
  });
  add("clap", "clap", "clap your hands # 0 # 4 # left arm # right arm\n", [](const Motion& m) {
    return std::vector<ProbeCheck>{
        check_at_least("wrists meet (< 10 cm)", wrist_meetings(m, whole(m)), kClapMeetings)};
  });
  add("sit_down", "sit down", "sit down # 0 # 5 # legs # spine\n", [](const Motion& m) {
    const DropReturn d = drop_from_top(m, whole(m), kPelvis);
    return std::vector<ProbeCheck>{
        check_at_least("pelvis drop (m)", d.drop, kSitDrop),
        check_at_least("pelvis still down at the end (m)", d.final_drop, kSitStays)};
  });
  add("jumping_jacks", "jumping jacks",
      "jumping jacks # 0 # 6 # left arm # legs # right arm # spine\n", [](const Motion& m) {
        return std::vector<ProbeCheck>{check_at_least(
            "cycles (hands over head, feet apart)", jumping_jack_cycles(m, whole(m)), kJackCycles)};
      });
  add("pick_up", "pick up (wrist below knee)",
      "pick something with the right hand # 0 # 5 # legs # right arm # spine\n",
      [](const Motion& m) {
        return std::vector<ProbeCheck>{check_at_most(
            "lowest wrist minus knee height (m)", wrist_below_knee(m, whole(m)), kPickBelowKnee)};
      });
  add("throw", "throw", "throw something with right hand # 0 # 3 # right arm\n",
      [](const Motion& m) {
        return std::vector<ProbeCheck>{check_at_least("wrist forward speed after wind-up (m/s)",
                                                      throw_release_speed(m, whole(m)),
                                                      kThrowSpeed)};
      });
  add("point", "point", "point with his right hand # 0 # 4 # right arm\n", [](const Motion& m) {
    return std::vector<ProbeCheck>{check_at_least("arm stretched at shoulder height (s)",
                                                  pointing_seconds(m, whole(m)), kPointSeconds)};
  });
  return v;
}

std::vector<ProbeSpec> make_suite() {
  std::vector<ProbeSpec> s;
  s.push_back({"walk forward", "walk forwards # 0 # 6 # legs\n", false,
               [](const Motion& m) { return walk_checks(m, whole(m), 1); }});
  s.push_back({"walk backwards", "walk backwards # 0 # 6 # legs\n", false,
               [](const Motion& m) { return walk_checks(m, whole(m), -1); }});
  s.push_back({"run", "run # 0 # 6 # legs\n", false, [](const Motion& m) {
                 return std::vector<ProbeCheck>{check_at_least(
                     "horizontal speed (m/s)", horizontal_speed(m, whole(m)), kRunSpeed)};
               }});
  s.push_back({"turn left", "turn left # 0 # 5 # legs\n", false,
               [](const Motion& m) { return turn_checks(m, 1); }});
  s.push_back({"turn right", "turn right # 0 # 5 # legs\n", false,
               [](const Motion& m) { return turn_checks(m, -1); }});
  s.push_back({"wave right hand", "wave with the right hand # 0 # 6 # right arm\n", false,
               [](const Motion& m) { return wave_checks(m, whole(m), true, kWaveReversals); }});
  s.push_back({"wave left hand", "wave with the left hand # 0 # 6 # left arm\n", false,
               [](const Motion& m) { return wave_checks(m, whole(m), false, kWaveReversals); }});
  s.push_back({"raise both hands", "raise both arms in the air # 0 # 5 # left arm # right arm\n",
               false, [](const Motion& m) { return raise_checks(m, true, true); }});
  s.push_back({"raise the left hand", "raise the left arm # 0 # 5 # left arm\n", false,
               [](const Motion& m) { return raise_checks(m, true, false); }});
  s.push_back({"raise the right hand", "raise the right arm # 0 # 5 # right arm\n", false,
               [](const Motion& m) { return raise_checks(m, false, true); }});
  s.push_back({"bow", "bow # 0 # 5 # head # spine\n", false, [](const Motion& m) {
                 const DropReturn d = drop_and_return(m, whole(m), kHead);
                 return std::vector<ProbeCheck>{
                     check_at_least("head drop (m)", d.drop, kBowDrop),
                     check_at_most("head still down at the end (m)", d.final_drop, kBowReturn)};
               }});
  s.push_back(
      {"stand idle", "stand still # 0 # 6 # legs\n", false, [](const Motion& m) {
         return std::vector<ProbeCheck>{
             check_at_most("pelvis excursion (m)", max_pelvis_excursion(m, whole(m)),
                           kIdleExcursion),
             check_at_most("horizontal speed (m/s)", horizontal_speed(m, whole(m)), kIdleSpeed)};
       }});
  s.push_back(
      {"pick something up",
       "pick something with the right hand # 0 # 6 # legs # right arm # spine\n", true,
       [](const Motion& m) {
         const double lo =
             std::min(min_height(m, whole(m), kLeftWrist), min_height(m, whole(m), kRightWrist));
         return std::vector<ProbeCheck>{check_at_most("lowest wrist height (m)", lo, kPickHeight)};
       }});
  s.push_back({"jump", "jump forward # 0 # 4 # legs # spine\n", true, jump_checks});
  s.push_back({"hop", "hop to the left # 0 # 4 # legs # spine\n", true, jump_checks});
  s.push_back({"walk + wave right hand (STMC)",
               "walking forward # 0.0 # 7.0 # legs\nwave the right hand # 3.0 # 5.0 # right arm\n",
               false, [](const Motion& m) {
                 const Range in = seconds(m, 3.0, 5.0);
                 std::vector<ProbeCheck> c;
                 c.push_back(check_at_least("forward speed in the overlap (m/s)",
                                            forward_speed(m, in), kWalkSpeed));
                 c.push_back(check_at_least("right wrist above shoulder in the overlap (frac)",
                                            fraction_above(m, in, kRightWrist, kRightShoulder),
                                            kRaisedFraction));
                 c.push_back(check_at_least("right wrist reversals in the overlap",
                                            lateral_reversals(m, in, kRightWrist, kRightShoulder),
                                            1));
                 c.push_back(check_at_least("forward speed before the wave (m/s)",
                                            forward_speed(m, seconds(m, 0.0, 3.0)), kWalkSpeed));
                 return c;
               }});
  s.push_back(
      {"walk then run (STMC)", "walk forwards # 0 # 5 # legs\nrun # 5 # 10 # legs\n", false,
       [](const Motion& m) {
         const double walk = horizontal_speed(m, seconds(m, 0.5, 4.5));
         const double run = horizontal_speed(m, seconds(m, 5.5, 9.5));
         return std::vector<ProbeCheck>{
             check_at_least("walk speed (m/s)", walk, kWalkSpeed),
             check_at_least("run / walk speed", walk > 1e-6 ? run / walk : 0, kRunOverWalk)};
       }});
  for (const auto& [action, spec] : new_action_specs()) s.push_back(spec);
  return s;
}

}  // namespace

const std::vector<ProbeSpec>& probe_suite() {
  static const std::vector<ProbeSpec> suite = make_suite();
  return suite;
}

const ProbeSpec* new_action_probe(const std::string& action) {
  static const auto specs = new_action_specs();
  for (const auto& [a, spec] : specs)
    if (a == action) {
      for (const auto& s : probe_suite())
        if (s.name == spec.name) return &s;
    }
  return nullptr;
}

namespace {
ProbeResult combine(const std::string& name, bool thin,
                    const std::vector<std::vector<ProbeCheck>>& per_sample) {
  ProbeResult r;
  r.name = name;
  r.thin_data = thin;
  r.samples = static_cast<int>(per_sample.size());
  if (per_sample.empty()) return r;
  for (const auto& checks : per_sample)
    r.samples_passed +=
        std::all_of(checks.begin(), checks.end(), [](const ProbeCheck& c) { return c.pass; });
  for (size_t i = 0; i < per_sample.front().size(); ++i) {
    std::vector<double> values;
    int passed = 0;
    for (const auto& checks : per_sample) {
      values.push_back(checks[i].value);
      passed += checks[i].pass;
    }
    ProbeCheck c = per_sample.front()[i];
    c.value = median(values);
    c.samples_passed = passed;
    std::sort(values.begin(), values.end());
    c.p90 = values[std::min(values.size() - 1, values.size() * 9 / 10)];
    c.pass = 2 * passed > r.samples;
    r.median_checks.push_back(c);
  }
  r.pass = 2 * r.samples_passed > r.samples;
  return r;
}
}  // namespace

ProbeResult judge_samples(const ProbeSpec& spec, const std::vector<Motion>& samples) {
  std::vector<std::vector<ProbeCheck>> per;
  for (const Motion& m : samples) per.push_back(spec.judge(m));
  ProbeResult r = combine(spec.name, spec.thin_data, per);
  r.new_action = spec.new_action;
  return r;
}

std::vector<ProbeResult> judge_relations(const std::vector<NamedMotions>& all) {
  std::map<std::string, const std::vector<Motion>*> by;
  for (const auto& n : all) by[n.probe] = &n.motions;
  std::vector<ProbeResult> out;
  if (by.count("walk forward") && by.count("run")) {
    std::vector<double> walk, run;
    for (const Motion& m : *by["walk forward"]) walk.push_back(horizontal_speed(m, whole(m)));
    for (const Motion& m : *by["run"]) run.push_back(horizontal_speed(m, whole(m)));
    const double w = median(walk), r = median(run);
    ProbeResult res;
    res.name = "run faster than walk";
    res.samples = static_cast<int>(std::min(walk.size(), run.size()));
    res.median_checks.push_back(
        check_at_least("median run / walk speed", w > 1e-6 ? r / w : 0, kRunOverWalk));
    res.median_checks.back().samples_passed = res.median_checks.back().pass ? res.samples : 0;
    res.median_checks.back().p90 = res.median_checks.back().value;
    res.pass = res.median_checks.back().pass;
    res.samples_passed = res.pass ? res.samples : 0;
    out.push_back(res);
  }
  return out;
}

ProbeResult judge_realism(const std::vector<NamedMotions>& all) {
  std::vector<std::vector<ProbeCheck>> per;
  for (const auto& n : all)
    for (const Motion& m : n.motions) {
      const Penetration p = floor_penetration(m);
      per.push_back(
          {check_at_most("foot skating in contact (m/s)", foot_skating(m), kMaxFootSkating),
           check_at_most("bone-length drift (std/mean)", bone_length_drift(m), kMaxBoneDrift),
           check_at_most("deepest foot below the floor (m)", p.max_depth, kMaxPenetration),
           check_at_most("frames with a foot > 3 cm below the floor (frac)", p.fraction,
                         kMaxPenetratingFrames)});
    }
  return combine("realism (all probe motions)", false, per);
}

}  // namespace stmc::probe
