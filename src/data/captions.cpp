#include "data/captions.h"

#include <algorithm>
#include <cctype>
#include <random>
#include <set>

#include "data/caption_catalogue.h"
#include "stmc/error.h"
#include "text/side_mirror.h"

namespace stmc::data {
namespace {

enum class Voice { kThird, kImperative, kGerund };

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool is_vowel(char c) {
  return c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u';
}

std::string inflect(const std::string& verb, Voice v) {
  switch (v) {
    case Voice::kThird:
      return verb_third_person(verb);
    case Voice::kGerund:
      return verb_gerund(verb);
    case Voice::kImperative:
      break;
  }
  return verb;
}

bool names_side(const std::string& t) {
  for (const char* p :
       {"{the_hand}", "{the_arm}", "{the_foot}", "{his_hand}", "{his_arm}", "{side}", "{clock}"})
    if (t.find(p) != std::string::npos) return true;
  return false;
}

bool usable(const std::string& t, const ActionSpec& a) {
  const bool known = a.side == Side::kLeft || a.side == Side::kRight || a.side == Side::kBoth;
  if (names_side(t) != known) return false;
  if ((t.find("{side}") != std::string::npos || t.find("{clock}") != std::string::npos) &&
      a.side == Side::kBoth)
    return false;
  if (t.find("{deg}") != std::string::npos && a.degrees <= 0) return false;
  return true;
}

std::string side_word(Side s) {
  return s == Side::kLeft ? "left" : "right";
}

std::string placeholder(const std::string& name, const ActionSpec& a) {
  const bool both = a.side == Side::kBoth;
  if (name == "side") return side_word(a.side);
  if (name == "deg") return std::to_string(a.degrees);
  if (name == "clock") return a.side == Side::kLeft ? "counterclockwise" : "clockwise";
  if (name == "the_hand") return both ? "both hands" : "the " + side_word(a.side) + " hand";
  if (name == "the_arm") return both ? "both arms" : "the " + side_word(a.side) + " arm";
  if (name == "the_foot") return both ? "both feet" : "the " + side_word(a.side) + " foot";
  if (name == "his_hand") return both ? "both hands" : "his " + side_word(a.side) + " hand";
  if (name == "his_arm") return both ? "both arms" : "his " + side_word(a.side) + " arm";
  throw_internal("caption template: unknown placeholder {" + name + "}");
}

std::string render(const std::string& t, Voice v, const ActionSpec& a) {
  if (!t.empty() && t[0] == '!') return t.substr(1);  // a fixed text ("applause")
  std::string out;
  for (size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '[' || c == '{') {
      const size_t close = t.find(c == '[' ? ']' : '}', i);
      if (close == std::string::npos) throw_internal("caption template: unclosed in '" + t + "'");
      const std::string inner = t.substr(i + 1, close - i - 1);
      if (c == '{' && inner == "your")  // "clap your hands" / "a person claps the hands"
        out += v == Voice::kImperative ? "your" : "the";
      else
        out += c == '[' ? inflect(inner, v) : placeholder(inner, a);
      i = close;
    } else {
      out += c;
    }
  }
  return out;
}

std::vector<std::string> phrases_for(const ActionSpec& a) {
  std::vector<std::string> all, ok;
  for (const auto& e : action_templates())
    if (a.action == e.key)
      for (const char* p : e.phrases) all.emplace_back(p);
  if (all.empty()) throw_invalid("captions: unknown action '" + a.action + "'");
  for (const auto& p : all)
    if (usable(p, a)) ok.push_back(p);
  if (ok.empty() && a.side != Side::kNone && a.side != Side::kUnknown) {
    // An action whose phrases never name a side (slash): its side only selects body parts.
    ActionSpec plain = a;
    plain.side = Side::kNone;
    for (const auto& p : all)
      if (usable(p, plain)) ok.push_back(p);
  }
  if (ok.empty())
    throw_invalid("captions: action '" + a.action + "' needs a side (left or right) in its label");
  return ok;
}

const StyleWords* find_style(const std::string& key) {
  for (const auto& s : style_words())
    if (key == s.key) return &s;
  return nullptr;
}

// Portable picks (std distributions differ between standard libraries).
size_t pick(std::mt19937_64& rng, size_t n) {
  return static_cast<size_t>(rng() % n);
}

std::string clean_free_text(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  while (!s.empty() && (std::isspace(static_cast<unsigned char>(s.back())) || s.back() == '.'))
    s.pop_back();
  size_t b = 0;
  while (b < s.size() && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  return s.substr(b);
}

std::string join_sequence(const std::vector<std::string>& vps, std::mt19937_64& rng) {
  if (vps.size() == 1) return vps[0];
  if (vps.size() == 2) {
    static const char* kJoin[] = {" and then ", ", then ", " and "};
    return vps[0] + kJoin[pick(rng, 3)] + vps[1];
  }
  std::string s = vps[0];
  for (size_t i = 1; i < vps.size(); ++i)
    s += (i + 1 == vps.size() ? " and then " : ", then ") + vps[i];
  return s;
}

}  // namespace

std::string verb_third_person(const std::string& verb) {
  if (verb == "do" || verb == "go") return verb + "es";
  if (ends_with(verb, "s") || ends_with(verb, "x") || ends_with(verb, "z") ||
      ends_with(verb, "ch") || ends_with(verb, "sh"))
    return verb + "es";
  if (verb.size() > 1 && verb.back() == 'y' && !is_vowel(verb[verb.size() - 2]))
    return verb.substr(0, verb.size() - 1) + "ies";
  return verb + "s";
}

std::string verb_gerund(const std::string& verb) {
  // Short verbs ending consonant-vowel-consonant double the consonant.
  static const std::set<std::string> kDouble = {"run",  "jog",  "hop",  "skip", "step", "stop",
                                                "sit",  "swim", "clap", "nod",  "grab", "drag",
                                                "trip", "dip",  "spin", "get",  "put",  "set"};
  if (ends_with(verb, "ie")) return verb.substr(0, verb.size() - 2) + "ying";
  if (kDouble.count(verb)) return verb + verb.back() + "ing";
  if (verb.size() > 2 && verb.back() == 'e' && !ends_with(verb, "ee") && !ends_with(verb, "ye"))
    return verb.substr(0, verb.size() - 1) + "ing";
  return verb + "ing";
}

std::vector<std::string> caption_actions() {
  std::vector<std::string> v;
  for (const auto& e : action_templates())
    if (std::find(v.begin(), v.end(), e.key) == v.end()) v.emplace_back(e.key);
  return v;
}

bool is_caption_action(const std::string& key) {
  for (const auto& e : action_templates())
    if (key == e.key) return true;
  return false;
}

BodyPartSet label_body_parts(const ClipLabel& label) {
  if (label.actions.empty()) return kAllBodyParts;
  const BodyPartSet arms = body_part_bit(BodyPart::kLeftArm) | body_part_bit(BodyPart::kRightArm);
  BodyPartSet parts = 0;
  for (const auto& a : label.actions) {
    const ActionTemplates* e = nullptr;
    for (const auto& t : action_templates())
      if (a.action == t.key) e = &t;
    if (!e) throw_invalid("captions: unknown action '" + a.action + "'");
    BodyPartSet p = e->parts;
    if (e->handed && (p & arms) != 0) {
      p &= static_cast<BodyPartSet>(~arms);
      if (a.side == Side::kLeft)
        p |= body_part_bit(BodyPart::kLeftArm);
      else if (a.side == Side::kRight)
        p |= body_part_bit(BodyPart::kRightArm);
      else
        p |= arms;
    }
    parts |= p;
  }
  return parts;
}

std::vector<Caption> make_captions(const ClipLabel& label, uint64_t seed, int n) {
  if (label.actions.empty() && label.free_texts.empty())
    throw_invalid("captions: clip label from '" + label.source + "' has no action and no text");
  const BodyPartSet parts = label_body_parts(label);
  std::vector<Caption> out;
  std::set<std::string> seen;
  auto add = [&](const std::string& text) {
    if (static_cast<int>(out.size()) < n && !text.empty() && seen.insert(text).second)
      out.push_back({text, parts});
  };
  for (const auto& t : label.free_texts) add(clean_free_text(t));
  if (label.actions.empty()) return out;

  std::vector<std::vector<std::string>> phrases;
  for (const auto& a : label.actions) phrases.push_back(phrases_for(a));
  const StyleWords* style = label.style.empty() ? nullptr : find_style(label.style);
  if (!label.style.empty() && label.style != "normal" && !style)
    throw_invalid("captions: unknown style '" + label.style + "'");

  // A clip of one mocap-extra action (issue 26: few clips each) always has its fixed texts and
  // its first phrase in the imperative, the atomic MTT texts' voice ("applause", "clap your
  // hands", "sit down", "throw something with right hand"), before the random captions.
  if (label.actions.size() == 1 && is_extra_action(label.actions[0].action)) {
    for (size_t i = 0; i < phrases[0].size(); ++i)
      if (i == 0 || phrases[0][i][0] == '!')
        add(render(phrases[0][i], Voice::kImperative, label.actions[0]));
  }
  std::mt19937_64 rng(seed);
  for (int attempt = 0; attempt < 20 * n && static_cast<int>(out.size()) < n; ++attempt) {
    const size_t r = pick(rng, 10);
    const Voice voice = r < 5 ? Voice::kThird : (r < 8 ? Voice::kImperative : Voice::kGerund);
    std::vector<std::string> vps;
    bool fixed = false;  // a fixed text ("!applause") of a one-action clip: no subject, no style
    for (size_t k = 0; k < label.actions.size(); ++k) {
      const std::string& p = phrases[k][pick(rng, phrases[k].size())];
      fixed = label.actions.size() == 1 && !p.empty() && p[0] == '!';
      vps.push_back(render(p, voice, label.actions[k]));
    }
    std::string body = join_sequence(vps, rng);
    std::string adverb, adjective;
    if (style && pick(rng, 4) != 0) {
      if (voice == Voice::kThird && pick(rng, 3) == 0)
        adjective = style->adjectives[pick(rng, style->adjectives.size())];
      else
        adverb = style->adverbs[pick(rng, style->adverbs.size())];
    }
    std::string text;
    if (fixed) {
      add(body);
      continue;
    }
    if (voice == Voice::kThird) {
      if (!adjective.empty()) {
        const char* kAdjSubjects[] = {"a ", "the "};
        text = std::string(kAdjSubjects[pick(rng, 2)]) + adjective + " person " + body;
      } else {
        text = std::string(caption_subjects()[pick(rng, caption_subjects().size())]) + " " + body;
      }
    } else {
      text = body;
    }
    if (!adverb.empty()) text += " " + adverb;
    add(text);
  }
  return out;
}

Caption mirror_caption(const Caption& c) {
  Caption m;
  m.text = text::mirror_side_words(c.text);
  const BodyPartSet l = body_part_bit(BodyPart::kLeftArm), r = body_part_bit(BodyPart::kRightArm);
  m.parts = static_cast<BodyPartSet>((c.parts & ~(l | r)) | ((c.parts & l) ? r : 0) |
                                     ((c.parts & r) ? l : 0));
  return m;
}

namespace {
void render_templates(const ActionTemplates& e, std::vector<std::string>* out) {
  const Side sides[] = {Side::kNone, Side::kLeft, Side::kRight, Side::kBoth};
  for (const char* p : e.phrases)
    for (Side s : sides) {
      const ActionSpec a{e.key, s, 90};
      if (!usable(p, a)) continue;
      for (Voice v : {Voice::kThird, Voice::kImperative, Voice::kGerund})
        out->push_back(render(p, v, a));
    }
}
}  // namespace

bool is_extra_action(const std::string& key) {
  static const char* kExtra[] = {"clap",       "sit_down",  "stand_up",  "jumping_jacks",
                                 "throw",      "dodge",     "thumbs_up", "nod",
                                 "shake_head", "fall_down", "roll",      "karate"};
  for (const char* k : kExtra)
    if (key == k) return true;
  return false;
}

std::vector<std::string> render_action_templates(const std::string& key) {
  std::vector<std::string> out;
  for (const auto& e : action_templates())
    if (key == e.key) render_templates(e, &out);
  return out;
}

std::vector<std::string> render_all_templates(bool with_extra_actions) {
  std::vector<std::string> out;
  for (const auto& e : action_templates())
    if (with_extra_actions || !is_extra_action(e.key)) render_templates(e, &out);
  for (const auto& s : style_words()) {
    for (const char* w : s.adverbs) out.emplace_back(w);
    for (const char* w : s.adjectives) out.emplace_back(std::string(w) + " person");
  }
  for (const char* s : caption_subjects()) out.emplace_back(s);
  out.emplace_back("and then, then and");
  return out;
}

}  // namespace stmc::data
