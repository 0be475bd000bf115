#include "probe/composition_probes.h"

#include <cmath>
#include <map>

#include "probe/motion_measures.h"

namespace stmc::probe {

namespace {

// The walk, run, idle and raised-wrist thresholds are the main suite's (probe_suite.h).
constexpr double kCircleDeg = 45.0;  // heading change of walking in a circle, 8 s
constexpr int kWaveReversals = 2;    // side-to-side reversals of the waving wrist in 4 s

struct Legs {
  const char* name;
  const char* text;
};
const Legs kLegs[] = {{"walk", "walk forwards"},
                      {"run", "run"},
                      {"walk in a circle", "walk in a circle clockwise"},
                      {"walk backwards", "walk backwards"},
                      {"stand", "stand still"}};

struct Arm {
  const char* action;
  ArmSide side;
  const char* text;
  const char* parts;
};
const Arm kArms[] = {
    {"raise", ArmSide::kLeft, "raise the left arm", "left arm"},
    {"raise", ArmSide::kRight, "raise the right arm", "right arm"},
    {"raise", ArmSide::kBoth, "raise both arms in the air", "left arm # right arm"},
    {"wave", ArmSide::kLeft, "wave with the left hand", "left arm"},
    {"wave", ArmSide::kRight, "wave with the right hand", "right arm"},
    {"wave", ArmSide::kBoth, "wave with both hands", "left arm # right arm"}};

// The leg action's check over a range.
std::vector<ProbeCheck> leg_checks(const std::string& legs, const Motion& m, Range r) {
  if (legs == "walk")
    return {check_at_least("forward speed (m/s)", forward_speed(m, r), kWalkSpeed)};
  if (legs == "run")
    return {check_at_least("horizontal speed (m/s)", horizontal_speed(m, r), kRunSpeed)};
  if (legs == "walk in a circle")  // clockwise seen from above: a turn to the right, < 0
    return {check_at_least("horizontal speed (m/s)", horizontal_speed(m, r), kWalkSpeed),
            check_at_most("heading change (deg, + = left)", heading_change_deg(m, r), -kCircleDeg)};
  if (legs == "walk backwards")
    return {check_at_most("forward speed (m/s)", forward_speed(m, r), -kBackwardsSpeed)};
  return {check_at_most("horizontal speed (m/s)", horizontal_speed(m, r), kIdleSpeed)};
}

std::vector<ProbeCheck> arm_checks(const std::string& action, ArmSide side, const Motion& m,
                                   Range r) {
  std::vector<ProbeCheck> c;
  for (const bool right : {false, true}) {
    if (side == ArmSide::kLeft && right) continue;
    if (side == ArmSide::kRight && !right) continue;
    const int wrist = right ? kRightWrist : kLeftWrist;
    const int shoulder = right ? kRightShoulder : kLeftShoulder;
    const std::string s = right ? "right" : "left";
    c.push_back(check_at_least(s + " wrist above shoulder (frac)",
                               fraction_above(m, r, wrist, shoulder), kRaisedFraction));
    if (action == "wave")
      c.push_back(check_at_least(s + " wrist side-to-side reversals",
                                 lateral_reversals(m, r, wrist, shoulder), kWaveReversals));
  }
  return c;
}

const char* mode_tag(GenerationMode mode) {
  return mode == GenerationMode::kStmc ? "STMC" : "SINC";
}

std::vector<CompositionProbe> make_suite() {
  std::vector<CompositionProbe> out;
  for (const GenerationMode mode : {GenerationMode::kStmc, GenerationMode::kSinc}) {
    for (const Legs& legs : kLegs)
      for (const Arm& arm : kArms) {
        CompositionProbe p;
        p.mode = mode;
        p.arm = arm.action;
        p.legs = legs.name;
        p.side = arm.side;
        p.arm_checks = arm.side == ArmSide::kBoth ? 2 : 1;
        if (p.arm == "wave") p.arm_checks *= 2;
        p.spec.name = std::string(arm.text) + " while " + legs.text + " (" + mode_tag(mode) + ")";
        p.spec.timeline = std::string(legs.text) + " # 0 # 8 # legs\n" + arm.text +
                          " # 2.5 # 6.5 # " + arm.parts + "\n";
        const std::string action = p.arm, leg_name = p.legs;
        const ArmSide side = p.side;
        p.spec.judge = [action, side, leg_name](const Motion& m) {
          const Range in = seconds(m, 2.5, 6.5);
          std::vector<ProbeCheck> c = arm_checks(action, side, m, in);
          for (ProbeCheck& l : leg_checks(leg_name, m, seconds(m, 0.0, 8.0))) c.push_back(l);
          return c;
        };
        out.push_back(std::move(p));
      }
    // Temporal: A then B on one track, every ordered pair of the straight leg actions.
    const Legs straight[] = {kLegs[0], kLegs[1], kLegs[3], kLegs[4]};
    for (const Legs& a : straight)
      for (const Legs& b : straight) {
        if (a.name == b.name) continue;
        CompositionProbe p;
        p.mode = mode;
        p.legs = std::string(a.name) + " then " + b.name;
        p.spec.name = std::string(a.text) + " then " + b.text + " (" + mode_tag(mode) + ")";
        p.spec.timeline = std::string(a.text) + " # 0 # 5 # legs\n" + b.text + " # 5 # 10 # legs\n";
        const std::string first = a.name, second = b.name;
        p.spec.judge = [first, second](const Motion& m) {
          std::vector<ProbeCheck> c;
          for (ProbeCheck& x : leg_checks(first, m, seconds(m, 0.5, 4.5))) {
            x.measure = "first: " + x.measure;
            c.push_back(x);
          }
          for (ProbeCheck& x : leg_checks(second, m, seconds(m, 5.5, 9.5))) {
            x.measure = "then: " + x.measure;
            c.push_back(x);
          }
          return c;
        };
        out.push_back(std::move(p));
      }
  }
  return out;
}

}  // namespace

const char* arm_side_name(ArmSide side) {
  switch (side) {
    case ArmSide::kLeft:
      return "left";
    case ArmSide::kRight:
      return "right";
    case ArmSide::kBoth:
      return "both";
    case ArmSide::kNone:
      return "-";
  }
  return "?";
}

const std::vector<CompositionProbe>& composition_suite() {
  static const std::vector<CompositionProbe> suite = make_suite();
  return suite;
}

bool arm_action_held(const CompositionProbe& probe, const std::vector<Motion>& samples) {
  if (probe.arm_checks == 0 || samples.empty()) return false;
  int held = 0;
  for (const Motion& m : samples) {
    const std::vector<ProbeCheck> c = probe.spec.judge(m);
    bool ok = true;
    for (int i = 0; i < probe.arm_checks && i < static_cast<int>(c.size()); ++i)
      ok = ok && c[i].pass;
    held += ok;
  }
  return 2 * held > static_cast<int>(samples.size());
}

std::vector<HeldCount> count_held(const std::vector<CompositionProbe>& probes,
                                  const std::vector<std::vector<Motion>>& samples) {
  std::map<std::pair<int, int>, HeldCount> by;
  for (size_t i = 0; i < probes.size() && i < samples.size(); ++i) {
    const CompositionProbe& p = probes[i];
    if (p.arm_checks == 0) continue;
    HeldCount& h = by[{static_cast<int>(p.mode), static_cast<int>(p.side)}];
    h.mode = p.mode;
    h.side = p.side;
    ++h.total;
    h.held += arm_action_held(p, samples[i]);
  }
  std::vector<HeldCount> out;
  for (auto& [k, v] : by) out.push_back(v);
  return out;
}

}  // namespace stmc::probe
