// Natural-language captions for motion-capture clips, generated from each source's labels by
// seeded templates with synonyms, with the STMC body parts each caption needs (docs/data.md).
//
// A clip is described by a ClipLabel: one or more actions in time order (ACCAD's
// "Run2Jump2Walk" is three), a side for handed actions, an optional style ("happy"), and any
// free-text descriptions the source gives (KIT sentences, CMU descriptions). make_captions()
// renders several varied captions in three voices, as the paper's texts mix them:
//   third person "a person walks forward happily", imperative "walk forwards" (the 60 atomic
//   MTT texts are imperative), gerund "walking forwards".
// Body parts follow the STMC semantics (spec §2, the atomic texts' labels): the parts the action
// needs, e.g. walk -> legs; wave with the right hand -> right arm; bow -> head + spine; pick
// something up -> legs + spine + the arm(s) used. A clip's parts are the union over its actions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "stmc/body_parts.h"

namespace stmc::data {

// Which side a handed action uses. kUnknown: the label does not say (the dataset builder may
// detect it from the motion, see detect_active_arms); captions then avoid naming a side.
enum class Side { kNone, kLeft, kRight, kBoth, kUnknown };

struct ActionSpec {
  std::string action;  // a key of the action catalogue (caption_actions())
  Side side = Side::kNone;
  int degrees = 0;  // turns: 45, 90, 135, 180; 0 = not given
};

struct ClipLabel {
  std::string source;                   // "bandai", "accad", ...
  std::vector<ActionSpec> actions;      // in time order; may be empty when free_texts is not
  std::string style;                    // a style key of the templates, or ""
  std::vector<std::string> free_texts;  // sentences given by the source, used as captions
};

struct Caption {
  std::string text;
  BodyPartSet parts = 0;
};

// The action keys the templates know.
std::vector<std::string> caption_actions();
bool is_caption_action(const std::string& key);

// The body parts a clip's actions need (union). Actions of unknown side use both arms.
// Clips with no catalogued action (free text only) get all parts.
BodyPartSet label_body_parts(const ClipLabel& label);

// Up to `n` distinct captions (free texts first, lower-cased), deterministic in `seed`.
// Throws Error(kInvalidInput) naming the action for a key that is not in the catalogue.
std::vector<Caption> make_captions(const ClipLabel& label, uint64_t seed, int n);

// The caption of the left/right mirrored motion: the words left <-> right and clockwise <->
// counterclockwise swapped, and the left/right arm body parts swapped.
Caption mirror_caption(const Caption& c);

// Every template of every action, every style word and subject rendered once in each voice and
// each applicable side (for the tests and the text vocabulary).
// `with_extra_actions` false: without the actions added for ../shared/mocap-extra (issue 26;
// is_extra_action), so that a vocabulary built from data without them is what it was before.
std::vector<std::string> render_all_templates(bool with_extra_actions = true);
// The templates of one action rendered in every voice and applicable side.
std::vector<std::string> render_action_templates(const std::string& key);
// The actions added for ../shared/mocap-extra (clap, sit_down, jumping_jacks, throw, ...).
bool is_extra_action(const std::string& key);

// Inflection of a verb for the three voices: "walk" -> "walks" / "walking"; "run" -> "running";
// "wave" -> "waving"; "lie" -> "lying"; "punch" -> "punches".
std::string verb_third_person(const std::string& verb);
std::string verb_gerund(const std::string& verb);

}  // namespace stmc::data
