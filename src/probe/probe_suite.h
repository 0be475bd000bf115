// The motion probes (issue 4 item 7, docs/probes.md): short timelines whose generated motions
// must pass physical checks with documented thresholds. Torch-free: the suite says what to
// generate and how to judge a motion; `stmc probe` (apps/stmc/cmd_probe.cpp) does the generating.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "stmc/motion.h"

namespace stmc::probe {

struct ProbeCheck {
  std::string measure;  // e.g. "forward speed (m/s)"
  double value = 0;
  std::string op;  // ">=" or "<="
  double threshold = 0;
  bool pass = false;
  int samples_passed = -1;  // in a ProbeResult: how many samples passed this check
  double p90 = 0;           // in a ProbeResult: the 90th percentile of the values
};

ProbeCheck check_at_least(std::string measure, double value, double threshold);
ProbeCheck check_at_most(std::string measure, double value, double threshold);

struct ProbeSpec {
  std::string name;      // "walk forward"
  std::string timeline;  // reference text format: "walk forwards # 0 # 6 # legs\n"
  // Actions whose data is a few clips (jump, hop, pick up): a failure is reported, not fatal.
  bool thin_data = false;
  std::function<std::vector<ProbeCheck>(const Motion&)> judge;
  // An action the shipped model was never trained on (issue 26: kick, punch, clap, sit down,
  // jumping jacks, throw, point, ...): expected to fail until a fine-tune on the mocap-extra
  // sets; reported as "FAIL (new action, expected)" and counted apart.
  bool new_action = false;
};

// The probes of the issue-26 actions, also in probe_suite() (after the others). Each judge also
// applies to the retarget of a source clip of that action (`stmc data check --probes`), keyed
// by its caption action: new_action_probe("clap") -> the clap probe, or nullptr.
const ProbeSpec* new_action_probe(const std::string& action);

// Every probe, in the order they are printed.
const std::vector<ProbeSpec>& probe_suite();

// A probe's verdict over several generated samples (seeds): each check's median value is shown,
// and the probe passes when a majority of the samples pass all of its checks.
struct ProbeResult {
  std::string name;
  bool thin_data = false;
  bool new_action = false;
  int samples = 0, samples_passed = 0;
  std::vector<ProbeCheck> median_checks;  // value = median over samples, pass = majority
  bool pass = false;
};
ProbeResult judge_samples(const ProbeSpec& spec, const std::vector<Motion>& samples);

// Checks that compare probes (e.g. run faster than walk) and realism checks over every
// generated motion (foot skating in contact, bone-length drift, feet below the floor).
struct NamedMotions {
  std::string probe;
  std::vector<Motion> motions;
};
std::vector<ProbeResult> judge_relations(const std::vector<NamedMotions>& all);
ProbeResult judge_realism(const std::vector<NamedMotions>& all);

// Action thresholds shared by the main and the composition suites (docs/probes.md gives the
// reasoning and the values measured on held-out motion capture).
inline constexpr double kWalkSpeed = 0.5;       // m/s forwards (people walk at 1.0-1.5)
inline constexpr double kBackwardsSpeed = 0.2;  // m/s backwards (slower: ~0.6 in our data)
inline constexpr double kRunSpeed = 1.5;        // m/s (our data: walk 1.1, run 2.4)
inline constexpr double kRaisedFraction = 0.3;  // frames with the wrist above its shoulder
inline constexpr double kIdleSpeed = 0.15;      // m/s

// New-action thresholds (issue 26; docs/probes.md, "New actions").
inline constexpr double kJumpClearance = 0.10;  // m both feet leave the floor, at once
inline constexpr double kKickAboveKnee = 0.0;   // m a foot above the other knee
inline constexpr double kPunchReach = 0.40;     // m a wrist ahead of its shoulder
inline constexpr double kPunchBack = 0.20;      // m it comes back from its peak by the end
inline constexpr int kClapMeetings = 3;         // wrists within 10 cm
inline constexpr double kSitDrop = 0.30;        // m the pelvis drops ...
inline constexpr double kSitStays = 0.25;       // ... and is still down by at the end
inline constexpr int kJackCycles = 3;           // hands above head with feet apart, then down
inline constexpr double kPickBelowKnee = 0.0;   // m: a wrist below knee height
inline constexpr double kThrowSpeed = 2.0;      // m/s forward wrist speed after a wind-up
inline constexpr double kPointSeconds = 0.5;    // s an arm is held stretched at shoulder height

// Realism thresholds (docs/probes.md).
inline constexpr double kMaxFootSkating = 0.30;        // m/s, mean foot speed while in contact
inline constexpr double kMaxBoneDrift = 0.05;          // mean over bones of std/mean length
inline constexpr double kMaxPenetration = 0.05;        // m, deepest foot joint below the floor
inline constexpr double kMaxPenetratingFrames = 0.05;  // fraction of frames > 3 cm below

}  // namespace stmc::probe
