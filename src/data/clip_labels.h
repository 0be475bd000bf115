// Clip labels from each source's own naming (docs/data.md, "Labels"):
//   Bandai Namco  dataset-N_{content}_{style}_{id}   (content and style lists in dataset/*/cfg/)
//   ACCAD Male1   Male1_B6_WalkBackwards, Male1_C20_Run2Jump2Walk ("To"/"2" separate actions)
//   ReActIdle     acted/ or genuine/ standing idle
//   CMU           the trial's description ("CMU data.csv", the bvh11 README) and KIT sentences
#pragma once

#include <string>
#include <vector>

#include "data/captions.h"
#include "stmc/motion.h"

namespace stmc::data {

// `stem`: the file name without folder and extension. Throws Error(kInvalidInput) naming the
// file for a name that does not follow the source's pattern or an unknown content/style.
ClipLabel bandai_label(const std::string& stem);
ClipLabel accad_label(const std::string& stem);
// `folder`: "acted" or "genuine".
ClipLabel reactidle_label(const std::string& folder);
// A CMU description ("walk on uneven terrain", "Start Hop Stop") plus any KIT sentences; the
// description is kept as a free text too. Actions come from keywords (parse_action_words).
ClipLabel cmu_label(const std::string& description, const std::vector<std::string>& kit_sentences);

// The actions of a ../shared/mocap-extra clip from its name (docs/data.md, "Extra sources"):
// Quaternius stack names ("HumanArmature|Man_Clapping", "CowBoyArmature|11Point": the
// armature, a character prefix and the Cowboy's ordinal are dropped), KayKit animation names
// ("Throw", "Jump_Full_Long"), and the "action" of the DeepMimic and AnimatedDrawings
// labels.json files ("jump forward", "kick (spin kick)"). Handed actions get Side::kUnknown (the
// builder reads the side from the motion). False, with *label untouched, for a clip whose name
// gives no action of the caption catalogue (weapon moves, poses, flips).
bool extra_clip_label(const std::string& source, const std::string& name, ClipLabel* label);

// Keyword parse of a short English action description into actions in time order, e.g.
// "Run Back Turn Run Forward" -> run_backwards, turn_around, run. Unknown words are ignored.
std::vector<ActionSpec> parse_action_words(const std::string& text);

// Which arm(s) a motion's gesture uses, from wrist motion relative to the shoulders
// (speed and height): kLeft/kRight when one arm moves at least 1.5 times as much as the other,
// else kBoth. joints: Motion::joints [T, 24, 3] (Z-up).
Side detect_active_arms(const Motion& motion);

// Replaces kUnknown sides of handed actions by detect_active_arms(motion).
void resolve_unknown_sides(ClipLabel* label, const Motion& motion);

}  // namespace stmc::data
