// The caption templates (internal to captions.cpp and its tests).
//
// Template syntax: a verb in brackets is inflected for the voice ("[walk] forward" ->
// "walks forward" / "walk forward" / "walking forward"). Placeholders:
//   {the_hand} "the left hand" | "the right hand" | "both hands"   (also {the_arm}, {the_foot})
//   {his_hand} "his left hand" | "his right hand" | "both hands"   (also {his_arm})
//   {side}     "left" | "right" (only for kLeft / kRight)
//   {clock}    "counterclockwise" | "clockwise" for a left / right turn seen from above
//   {deg}      the turn angle in degrees (only when the label gives one)
// A template that names a side is only used when the side is known, a template without one
// only when it is not (so every caption names the side its body parts use).
#pragma once

#include <string>
#include <vector>

#include "stmc/body_parts.h"

namespace stmc::data {

struct ActionTemplates {
  const char* key;
  BodyPartSet parts;  // for handed actions the arm bits are replaced by the side's arm(s)
  bool handed;        // the side selects the arm(s) (kick: the foot, parts stay legs)
  std::vector<const char*> phrases;
};

struct StyleWords {
  const char* key;
  std::vector<const char*> adverbs;     // "happily", "in a happy way"
  std::vector<const char*> adjectives;  // "happy" (for "a happy person")
};

const std::vector<ActionTemplates>& action_templates();
const std::vector<StyleWords>& style_words();
const std::vector<const char*>& caption_subjects();

}  // namespace stmc::data
