#include "text/arm_side_rules.h"

#include <set>

namespace stmc::text {
namespace {

// Singular arm words and their plurals.
const std::set<std::string>& singular_arm_words() {
  static const std::set<std::string> s = {"hand", "arm",    "wrist", "fist",    "elbow",
                                          "palm", "finger", "thumb", "forearm", "handed"};
  return s;
}
const std::set<std::string>& plural_arm_words() {
  static const std::set<std::string> s = {"hands", "arms",    "wrists", "fists",   "elbows",
                                          "palms", "fingers", "thumbs", "forearms"};
  return s;
}
// Words that may sit between a side word and its arm word.
bool is_filler(const std::string& t) {
  static const std::set<std::string> s = {"the", "his", "her", "their", "its",  "one", "a",
                                          "an",  "and", "or",  "my",    "your", "own"};
  return s.count(t) != 0;
}

}  // namespace

const char* arm_side_name(ArmSide s) {
  switch (s) {
    case ArmSide::kLeft:
      return "left";
    case ArmSide::kRight:
      return "right";
    case ArmSide::kBoth:
      return "both";
    case ArmSide::kUnspecified:
      break;
  }
  return "unspecified";
}

bool is_side_word(const std::string& t) {
  return t == "left" || t == "right" || t == "both";
}

ArmSide arm_side_of(const std::vector<std::string>& tokens) {
  bool left = false, right = false;
  for (size_t j = 0; j < tokens.size(); ++j) {
    const bool singular = singular_arm_words().count(tokens[j]) != 0;
    const bool plural = plural_arm_words().count(tokens[j]) != 0;
    if (!singular && !plural) continue;
    bool l = false, r = false;
    // Walk back over side words and fillers ("the left and the right hand").
    for (size_t k = j; k-- > 0;) {
      const std::string& t = tokens[k];
      if (t == "left") {
        l = true;
      } else if (t == "right") {
        r = true;
      } else if (t == "both") {
        l = r = true;
      } else if (!is_filler(t)) {
        break;
      }
    }
    if (plural && !l && !r) l = r = true;  // "raise the hands": both
    left = left || l;
    right = right || r;
  }
  if (left && right) return ArmSide::kBoth;
  if (left) return ArmSide::kLeft;
  if (right) return ArmSide::kRight;
  return ArmSide::kUnspecified;
}

BodyPartSet arm_bits(ArmSide s) {
  const BodyPartSet l = body_part_bit(BodyPart::kLeftArm), r = body_part_bit(BodyPart::kRightArm);
  switch (s) {
    case ArmSide::kLeft:
      return l;
    case ArmSide::kRight:
      return r;
    case ArmSide::kBoth:
    case ArmSide::kUnspecified:
      break;
  }
  return static_cast<BodyPartSet>(l | r);
}

}  // namespace stmc::text
