#include "text/body_part_phrases.h"

#include <string>

namespace stmc::text {
namespace {

constexpr BodyPartSet kL = body_part_bit(BodyPart::kLeftArm);
constexpr BodyPartSet kR = body_part_bit(BodyPart::kRightArm);
constexpr BodyPartSet kA = kL | kR;  // the arm(s) used: follows the side for handed phrases
constexpr BodyPartSet kG = body_part_bit(BodyPart::kLegs);
constexpr BodyPartSet kH = body_part_bit(BodyPart::kHead);
constexpr BodyPartSet kS = body_part_bit(BodyPart::kSpine);

struct Phrase {
  const char* text;  // "{hand}": rendered with each side
  BodyPartSet parts;
};

const Phrase kPhrases[] = {
    // A hand at the face or head: the arm and the head.
    {"drink from a cup with {hand}", kA | kH},
    {"drink water holding the glass in {hand}", kA | kH},
    {"take a sip of coffee with {hand}", kA | kH},
    {"eat an apple with {hand}", kA | kH},
    {"eat soup with a spoon in {hand}", kA | kH},
    {"bring food to the mouth with {hand}", kA | kH},
    {"make a phone call holding the phone in {hand}", kA | kH},
    {"answer the phone with {hand}", kA | kH},
    {"speak on a cellphone with {hand}", kA | kH},
    {"brush the teeth with {hand}", kA | kH},
    {"comb the hair with {hand}", kA | kH},
    {"scratch the head with {hand}", kA | kH},
    {"put {hand} on top of the head", kA | kH},
    {"rub the neck with {hand}", kA | kH},
    {"wipe the forehead with {hand}", kA | kH},
    {"cover the mouth with {hand}", kA | kH},
    {"blow a kiss with {hand}", kA | kH},
    {"smoke a cigarette with {hand}", kA | kH},
    {"put on a hat with {hand}", kA | kH},
    {"shield the eyes from the sun with {hand}", kA | kH},
    // The arm alone.
    {"throw a ball with {hand}", kA},
    {"toss a stone with {hand}", kA},
    {"catch a ball with {hand}", kA},
    {"knock on a door with {hand}", kA},
    {"open a door with {hand}", kA},
    {"press a button with {hand}", kA},
    {"write on a board with {hand}", kA},
    {"draw a circle in the air with {hand}", kA},
    {"stir a pot with {hand}", kA},
    {"pour water from a bottle with {hand}", kA},
    {"hammer a nail with {hand}", kA},
    {"paint a wall with {hand}", kA},
    {"wipe a table with {hand}", kA},
    {"shake hands with someone using {hand}", kA},
    {"give a thumbs up with {hand}", kA},
    {"snap the fingers of {hand}", kA},
    {"swat a fly with {hand}", kA},
    {"flip a coin with {hand}", kA},
    {"hold an umbrella in {hand}", kA},
    {"salute with {hand}", kA},
    {"stretch {hand} out in front", kA},
    {"reach for a shelf with {hand}", kA},
    // Both arms, no side.
    {"clap", kA},
    {"clap the hands", kA},
    {"applaud", kA},
    {"give a round of applause", kA},
    {"cheer and clap", kA},
    {"play the piano", kA},
    {"play the drums", kA},
    {"play the flute", kA},
    {"play the trumpet", kA},
    {"play the cello", kA},
    {"play the saxophone", kA},
    {"play a harp", kA},
    {"play an instrument", kA},
    {"type on a keyboard", kA},
    {"juggle balls", kA},
    {"knit a scarf", kA},
    {"fold a towel", kA},
    {"conduct an orchestra", kA},
    {"cross the arms", kA},
    {"fold the arms", kA},
    {"stretch the arms", kA},
    {"shrug the shoulders", kA},
    {"row a boat", kA | kS},
    {"pull a rope", kA | kS},
    {"push a heavy box", kA | kG | kS},
    // Legs and spine.
    {"sit down on a chair", kG | kS},
    {"sit on the floor", kG | kS},
    {"take a seat", kG | kS},
    {"stand up from a chair", kG | kS},
    {"get up from the chair", kG | kS},
    {"kneel down", kG | kS},
    {"kneel on one knee", kG | kS},
    {"jump backwards", kG | kS},
    {"jump back", kG | kS},
    {"jump sideways", kG | kS},
    {"jump in place", kG | kS},
    {"jump over an obstacle", kG | kS},
    // Head and spine, or the head alone.
    {"dodge a punch", kH | kS},
    {"duck to avoid a blow to the head", kH | kS},
    {"lean away from an incoming ball", kH | kS},
    {"lean back", kH | kS},
    {"look over the shoulder", kH | kS},
    {"nod the head", kH},
    {"shake the head", kH},
    {"look up at the sky", kH},
    {"look down at the floor", kH},
    {"tilt the head to the side", kH},
    // The whole body.
    {"play tennis", kAllBodyParts},
    {"play basketball", kAllBodyParts},
    {"play baseball", kAllBodyParts},
    {"swing a baseball bat", kAllBodyParts},
    {"play volleyball", kAllBodyParts},
    {"play badminton", kAllBodyParts},
    {"do a cartwheel", kAllBodyParts},
    {"do push ups", kAllBodyParts},
    {"do yoga", kAllBodyParts},
    {"swim", kAllBodyParts},
    {"ski down a slope", kAllBodyParts},
    {"shovel snow", kAllBodyParts},
    {"sweep the floor with a broom", kAllBodyParts},
    {"do aerobics", kAllBodyParts},
    {"do calisthenics exercises", kA | kG | kS},
    {"do a burpee", kA | kG | kS},
};

void render(const Phrase& p, std::vector<LabelledText>* out) {
  const std::string t = p.text;
  const size_t at = t.find("{hand}");
  if (at == std::string::npos) {
    out->push_back({t, p.parts});
    return;
  }
  const BodyPartSet rest = static_cast<BodyPartSet>(p.parts & ~kA);
  auto put = [&](const std::string& words, BodyPartSet arms) {
    out->push_back(
        {t.substr(0, at) + words + t.substr(at + 6), static_cast<BodyPartSet>(rest | arms)});
  };
  for (const char* side : {"left", "right"}) {
    const BodyPartSet arm = side[0] == 'l' ? kL : kR;
    const std::string s = side;
    for (const std::string& w :
         {"the " + s + " hand", "his " + s + " hand", s + " hand", "the " + s + " arm"})
      put(w, arm);
  }
  put("both hands", kA);
}

}  // namespace

std::vector<LabelledText> supplementary_labelled_phrases() {
  std::vector<LabelledText> out;
  for (const auto& p : kPhrases) render(p, &out);
  return out;
}

}  // namespace stmc::text
