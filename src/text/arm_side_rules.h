// The rule layer of the body-part predictor (docs/bodyparts.md, "Left and right"): which arm(s)
// a prompt's hand/arm words name. The learned model never sees the side words (they are left
// out of its pooled word vectors), so it predicts only "an arm is involved"; this layer then
// decides left / right / both from the words. The rules follow the caption catalogue's
// conventions (src/data/caption_catalogue.cpp: "{the_hand}" = "the left hand" | "the right
// hand" | "both hands"; an action whose side is unknown uses both arms), not the MTT texts.
#pragma once

#include <string>
#include <vector>

#include "stmc/body_parts.h"

namespace stmc::text {

enum class ArmSide { kUnspecified, kLeft, kRight, kBoth };

const char* arm_side_name(ArmSide s);  // "unspecified", "left", "right", "both"

// Side words (left, right, both) are not fed to the learned model.
bool is_side_word(const std::string& token);

// The arm side named by the tokens (tokenize() output):
//   - an arm word (hand, arm, wrist, fist, elbow, palm, finger, ..., singular or plural) takes
//     the side words just before it ("the left hand", "his right arm", "left and right hands",
//     "both hands"), skipping only determiners and "and"/"or"; "left-handed" counts too;
//   - left and right together, or "both", give kBoth; a plural arm word with no side
//     ("raise the hands", "clap hands") gives kBoth;
//   - side words not attached to an arm word ("turn left", "on the right foot") are ignored;
//   - no arm word with a side: kUnspecified (the caller uses both arms, as the catalogue does).
// Several arm words: the union of their sides.
ArmSide arm_side_of(const std::vector<std::string>& tokens);

// The arm bits for a side; kUnspecified -> both arms.
BodyPartSet arm_bits(ArmSide s);

}  // namespace stmc::text
