// Composition probes (issue 18, docs/probes.md "Composition"): every arm action (raise, wave;
// left, right, both) over every leg action the data covers (walk, run, walk in a circle, walk
// backwards, stand), generated with STMC and with SINC on the same seeds, and temporal pairs
// (A then B on one track). `stmc probe --suite compose` runs them. Torch-free.
#pragma once

#include <string>
#include <vector>

#include "probe/probe_suite.h"
#include "stmc/engine.h"

namespace stmc::probe {

enum class ArmSide { kLeft, kRight, kBoth, kNone };
const char* arm_side_name(ArmSide side);  // "left", "right", "both", "-"

struct CompositionProbe {
  ProbeSpec spec;  // spec.judge: the arm checks first (arm_checks of them), then the leg checks
  GenerationMode mode = GenerationMode::kStmc;
  std::string arm;   // "raise", "wave" ("" for temporal pairs)
  std::string legs;  // "walk", "run", ... (temporal: "walk then run")
  ArmSide side = ArmSide::kNone;
  int arm_checks = 0;
};

// The spatial compositions (each in STMC and SINC) and the temporal pairs (STMC and SINC), in
// the order they are printed. Arm prompt 2.5–6.5 s over a leg prompt 0–8 s; temporal: A on
// 0–5 s, B on 5–10 s, both on the legs.
const std::vector<CompositionProbe>& composition_suite();

// Whether a majority of the samples pass the arm checks (the first arm_checks of judge's).
bool arm_action_held(const CompositionProbe& probe, const std::vector<Motion>& samples);

// The summary: per mode and arm side, in how many spatial compositions the arm action held.
struct HeldCount {
  GenerationMode mode = GenerationMode::kStmc;
  ArmSide side = ArmSide::kNone;
  int held = 0, total = 0;
};
std::vector<HeldCount> count_held(const std::vector<CompositionProbe>& probes,
                                  const std::vector<std::vector<Motion>>& samples);

}  // namespace stmc::probe
