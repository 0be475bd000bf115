#include "data/clip_labels.h"

#include <cctype>
#include <cmath>
#include <map>

#include "stmc/error.h"

namespace stmc::data {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out(1);
  for (char c : s) {
    if (c == sep)
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}

// Lower-case words; CamelCase, digits and punctuation split words ("Run2Jump" -> run 2 jump).
std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> w;
  std::string cur;
  auto flush = [&] {
    if (!cur.empty()) w.push_back(cur);
    cur.clear();
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (std::isalpha(c)) {
      if (std::isupper(c) && !cur.empty() && !std::isdigit(static_cast<unsigned char>(cur.back())))
        flush();
      if (!cur.empty() && std::isdigit(static_cast<unsigned char>(cur.back()))) flush();
      cur += static_cast<char>(std::tolower(c));
    } else if (std::isdigit(c)) {
      if (!cur.empty() && !std::isdigit(static_cast<unsigned char>(cur.back()))) flush();
      cur += static_cast<char>(c);
    } else {
      flush();
    }
  }
  flush();
  return w;
}

bool is_number(const std::string& w) {
  return !w.empty() && std::isdigit(static_cast<unsigned char>(w[0]));
}

}  // namespace

std::vector<ActionSpec> parse_action_words(const std::string& text) {
  const auto w = words_of(text);
  std::vector<ActionSpec> acts;
  std::string loco;  // "walk" / "run": the last locomotion, for "turn ... forward"
  bool slow = false, quick = false;
  auto push = [&](const std::string& a, Side s = Side::kNone, int deg = 0) {
    if (!acts.empty() && acts.back().action == a && acts.back().side == s) return;
    acts.push_back({a, s, deg});
  };
  auto side_at = [&](size_t i) {
    for (size_t k = i; k < w.size() && k < i + 3; ++k) {
      if (w[k] == "left") return Side::kLeft;
      if (w[k] == "right") return Side::kRight;
    }
    return Side::kNone;
  };
  for (size_t i = 0; i < w.size(); ++i) {
    const std::string& x = w[i];
    const std::string next = i + 1 < w.size() ? w[i + 1] : "";
    if (x == "slow" || x == "slowly")
      slow = true;
    else if (x == "quick" || x == "quickly" || x == "fast")
      quick = true;
    else if (x == "walk" || x == "walks" || x == "walking") {
      loco = "walk";
      push(slow ? "walk_slow" : (quick ? "walk_fast" : "walk"));
      slow = quick = false;
    } else if (x == "run" || x == "runs" || x == "running" || x == "jog" || x == "jogging") {
      loco = "run";
      push(quick ? "dash" : "run");
      quick = false;
    } else if (x == "back" || x == "backwards" || x == "backward") {
      if (!acts.empty()) {
        auto& a = acts.back().action;
        if (a == "walk" || a == "walk_slow" || a == "walk_fast")
          a = "walk_backwards";
        else if (a == "run" || a == "dash")
          a = "run_backwards";
        else if (a == "crawl")
          a = "crawl_backwards";
      }
    } else if (x == "turn" || x == "trun" || x == "turns") {
      const Side s = side_at(i + 1);
      int deg = 0;
      for (size_t k = i + 1; k < w.size() && k < i + 4; ++k)
        if (is_number(w[k])) deg = std::stoi(w[k]);
      if (s != Side::kNone) {
        const bool moving =
            !acts.empty() && (acts.back().action == "walk" || acts.back().action == "run");
        if (moving)
          acts.back() = {acts.back().action + "_turn", s, deg};
        else
          push("turn", s, deg);
      } else {
        push("turn_around");
      }
    } else if ((x == "forward" || x == "forwards") && !acts.empty() && !loco.empty() &&
               (acts.back().action == "turn_around" || acts.back().action == "walk_backwards" ||
                acts.back().action == "run_backwards")) {
      push(loco);  // "WalkBackToForward", "RunBackTurnRunForward"
    } else if ((x == "side" && (next == "step" || next == "steps")) || x == "sidestep" ||
               x == "sideways") {
      // Only with a direction: "sideways" alone does not say which way the body parts go.
      const Side s = side_at(i + 1);
      if (s != Side::kNone) push("walk_sideways", s);
      quick = false;
    } else if (x == "stand" || x == "standing" || x == "idle")
      push("stand");
    else if (x == "sway")
      push("sway");
    else if (x == "swing" && (next == "arms"))
      push("swing_arms");
    else if (x == "look" && next == "around")
      push("look_around");
    else if (x == "crouch" || x == "squat")
      push("crouch");
    else if (x == "lie" || x == "lying")
      push("lie_down");
    else if (x == "crawl" || x == "crawling")
      push("crawl");
    else if (x == "skip" || x == "skipping")
      push("skip");
    else if (x == "hop" || x == "hops" || x == "hopping")
      push("hop");
    else if (x == "jump" || x == "jumps" || x == "jumping")
      push("jump");
    else if (x == "leap")
      push("leap");
    else if (x == "pick" || x == "pickup" || x == "scoop" || x == "lift")
      push("pick_up", Side::kBoth);
    else if (x == "put")
      push("put_down");
    else if (x == "with" && next == "box" && !acts.empty() &&
             (acts.back().action == "walk" || acts.back().action == "run"))
      acts.back() = {"carry", Side::kNone, 0};
    else if (x == "punch" || x == "strike")
      push("punch", Side::kUnknown);
    else if (x == "kick")
      push("kick", Side::kUnknown);
    else if (x == "dance")
      push("dance");
    else if (x == "sword" || x == "swordplay" || x == "slash")
      push("slash", Side::kUnknown);
    else if (x == "climb")
      push("climb");
    else if (x == "wave")
      push("wave", Side::kUnknown);
    else if (x == "stop")
      push("stop");
  }
  return acts;
}

ClipLabel bandai_label(const std::string& stem) {
  // dataset-N_{content}_{style}_{id}
  const auto parts = split(stem, '_');
  if (parts.size() != 4 || parts[0].rfind("dataset-", 0) != 0)
    throw_invalid("bandai: '" + stem + "' is not dataset-N_{content}_{style}_{id}");
  static const std::map<std::string, ActionSpec> kContent = {
      {"walk", {"walk"}},
      {"run", {"run"}},
      {"dash", {"dash"}},
      {"walk-back", {"walk_backwards"}},
      {"walk-left", {"walk_sideways", Side::kLeft}},
      {"walk-right", {"walk_sideways", Side::kRight}},
      {"walk-turn-left", {"walk_turn", Side::kLeft}},
      {"walk-turn-right", {"walk_turn", Side::kRight}},
      {"bow", {"bow"}},
      {"bye", {"wave_bye", Side::kUnknown}},
      {"byebye", {"wave_bye", Side::kUnknown}},
      {"guide", {"point", Side::kUnknown}},
      {"respond", {"respond", Side::kUnknown}},
      {"call", {"call", Side::kUnknown}},
      {"punch", {"punch", Side::kUnknown}},
      {"kick", {"kick", Side::kNone}},
      {"slash", {"slash", Side::kUnknown}},
      {"dance-long", {"dance"}},
      {"dance-short", {"dance"}},
      {"wave-both-hands", {"wave", Side::kBoth}},
      {"wave-left-hand", {"wave", Side::kLeft}},
      {"wave-right-hand", {"wave", Side::kRight}},
      {"raise-up-both-hands", {"raise", Side::kBoth}},
      {"raise-up-left-hand", {"raise", Side::kLeft}},
      {"raise-up-right-hand", {"raise", Side::kRight}},
  };
  static const std::map<std::string, std::string> kStyle = {{"normal", ""},
                                                            {"happy", "happy"},
                                                            {"sad", "sad"},
                                                            {"angry", "angry"},
                                                            {"proud", "proud"},
                                                            {"not-confident", "not-confident"},
                                                            {"masculinity", "masculine"},
                                                            {"masculine", "masculine"},
                                                            {"feminine", "feminine"},
                                                            {"childish", "childish"},
                                                            {"children", "childish"},
                                                            {"old", "old"},
                                                            {"elderly", "old"},
                                                            {"tired", "tired"},
                                                            {"exhausted", "tired"},
                                                            {"active", "active"},
                                                            {"musical", "musical"},
                                                            {"giant", "giant"},
                                                            {"chimpira", "chimpira"},
                                                            {"youthful", "youthful"}};
  auto c = kContent.find(parts[1]);
  if (c == kContent.end())
    throw_invalid("bandai: '" + stem + "': unknown content '" + parts[1] + "'");
  auto s = kStyle.find(parts[2]);
  if (s == kStyle.end()) throw_invalid("bandai: '" + stem + "': unknown style '" + parts[2] + "'");
  ClipLabel l;
  l.source = "bandai";
  l.actions = {c->second};
  l.style = s->second;
  return l;
}

ClipLabel accad_label(const std::string& stem) {
  // Male1_<letter><number>_<CamelCaseActions>[_Take_001 | _Working]
  const auto parts = split(stem, '_');
  if (parts.size() < 3 || parts[0] != "Male1")
    throw_invalid("accad: '" + stem + "' is not Male1_<id>_<Actions>");
  ClipLabel l;
  l.source = "accad";
  // "To" and "2" separate the actions of a clip; parse_action_words keeps their order.
  l.actions = parse_action_words(parts[2]);
  if (l.actions.empty())
    throw_invalid("accad: '" + stem + "': no known action in '" + parts[2] + "'");
  // Skipping a "stand" that only starts or ends a clip would lose its still frames: keep it.
  return l;
}

ClipLabel reactidle_label(const std::string& folder) {
  if (folder != "acted" && folder != "genuine")
    throw_invalid("reactidle: folder '" + folder + "' is neither acted nor genuine");
  ClipLabel l;
  l.source = "reactidle";
  l.actions = {{"stand"}};
  l.style = folder;
  return l;
}

ClipLabel cmu_label(const std::string& description, const std::vector<std::string>& kit_sentences) {
  ClipLabel l;
  l.source = "cmu";
  l.free_texts = kit_sentences;
  // Actions only from short descriptions ("slow walk", "run/jog", "Start Hop Stop") or from
  // the short head or tail of "topic - details" ("dance - ...", "playground - climb"): the
  // keyword parse of longer ones ("basketball - forward dribble, 90-degree left turns") is
  // not reliable. Longer descriptions are captions as they are, with all body parts.
  std::vector<std::string> candidates;
  const size_t dash = description.find(" - ");
  if (dash != std::string::npos) {
    candidates.push_back(description.substr(0, dash));
    candidates.push_back(description.substr(dash + 3));
  }
  candidates.push_back(description);
  for (const auto& c : candidates) {
    if (words_of(c).size() > 3) continue;
    l.actions = parse_action_words(c);
    if (!l.actions.empty()) break;
  }
  const auto w = words_of(description);
  if (!(w.size() <= 3 && !l.actions.empty())) l.free_texts.push_back(description);
  if (l.actions.empty() && l.free_texts.empty())
    throw_invalid("cmu: empty description and no sentences");
  return l;
}

Side detect_active_arms(const Motion& m) {
  const int n = m.n_frames;
  if (n < 2 || m.joints.size() != static_cast<size_t>(n) * kNumJoints * 3) return Side::kBoth;
  // Per arm: mean speed of the wrist relative to its shoulder plus mean height of the wrist
  // above the shoulder's height minus 0.5 m (a hanging arm scores ~0).
  double score[2] = {0, 0};
  const int wrist[2] = {20, 21}, shoulder[2] = {16, 17};
  for (int s = 0; s < 2; ++s) {
    double speed = 0, lift = 0;
    for (int t = 0; t < n; ++t) {
      const double* q = &m.joints[static_cast<size_t>(t) * kNumJoints * 3];
      double rel[3];
      for (int c = 0; c < 3; ++c) rel[c] = q[3 * wrist[s] + c] - q[3 * shoulder[s] + c];
      lift += std::max(0.0, rel[2] + 0.5);
      if (t > 0) {
        const double* p = &m.joints[static_cast<size_t>(t - 1) * kNumJoints * 3];
        double d2 = 0;
        for (int c = 0; c < 3; ++c) {
          const double prev = p[3 * wrist[s] + c] - p[3 * shoulder[s] + c];
          d2 += (rel[c] - prev) * (rel[c] - prev);
        }
        speed += std::sqrt(d2) * m.fps;
      }
    }
    score[s] = speed / (n - 1) + lift / n;
  }
  if (score[0] > 1.5 * score[1]) return Side::kLeft;
  if (score[1] > 1.5 * score[0]) return Side::kRight;
  return Side::kBoth;
}

void resolve_unknown_sides(ClipLabel* label, const Motion& motion) {
  bool any = false;
  for (const auto& a : label->actions) any = any || a.side == Side::kUnknown;
  if (!any) return;
  const Side s = detect_active_arms(motion);
  for (auto& a : label->actions)
    if (a.side == Side::kUnknown) a.side = s;
}

}  // namespace stmc::data

namespace stmc::data {

bool extra_clip_label(const std::string& source, const std::string& name_in, ClipLabel* label) {
  // The clip's own name: after the armature ("Armature|Clip"), without a character prefix
  // (Man_, Female_, Robot_, Alien_) or the Cowboy's leading ordinal ("11Point").
  std::string name = name_in;
  if (const size_t bar = name.rfind('|'); bar != std::string::npos) name = name.substr(bar + 1);
  for (const char* prefix : {"Man_", "Female_", "Robot_", "Alien_"})
    if (name.rfind(prefix, 0) == 0) name = name.substr(std::string(prefix).size());
  size_t digits = 0;
  while (digits < name.size() && std::isdigit(static_cast<unsigned char>(name[digits]))) ++digits;
  if (digits < name.size()) name = name.substr(digits);
  for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  struct Entry {
    const char* name;
    const char* action;
    Side side;
  };
  static const Entry kEntries[] = {
      // Quaternius (Men, Women, Alien, Robot, Cowboy, Knight)
      {"clapping", "clap", Side::kNone},
      {"sitting", "sit_down", Side::kNone},
      {"standing", "stand_up", Side::kNone},
      {"punch", "punch", Side::kUnknown},
      {"jump", "jump", Side::kNone},
      {"runningjump", "leap", Side::kNone},
      {"walkjump", "leap", Side::kNone},
      {"swordslash", "slash", Side::kUnknown},
      {"walk", "walk", Side::kNone},
      {"walking", "walk", Side::kNone},
      {"run", "run", Side::kNone},
      {"running", "run", Side::kNone},
      {"idle", "stand", Side::kNone},
      {"death", "fall_down", Side::kNone},
      {"wave", "wave", Side::kUnknown},
      {"thumbsup", "thumbs_up", Side::kUnknown},
      {"yes", "nod", Side::kNone},
      {"no", "shake_head", Side::kNone},
      {"dance", "dance", Side::kNone},
      {"russiandance", "dance", Side::kNone},
      {"point", "point", Side::kUnknown},
      {"dodge", "dodge", Side::kNone},
      {"frontdodge", "dodge", Side::kNone},
      {"roll", "roll", Side::kNone},
      // KayKit
      {"throw", "throw", Side::kUnknown},
      {"pickup", "pick_up", Side::kUnknown},
      {"jump_full_long", "jump", Side::kNone},
      {"jump_full_short", "jump", Side::kNone},
      {"walking_a", "walk", Side::kNone},
      {"walking_b", "walk", Side::kNone},
      {"walking_c", "walk", Side::kNone},
      {"running_a", "run", Side::kNone},
      {"running_b", "run", Side::kNone},
      {"idle_a", "stand", Side::kNone},
      {"idle_b", "stand", Side::kNone},
      {"death_a", "fall_down", Side::kNone},
      {"death_b", "fall_down", Side::kNone},
      // labels.json actions (DeepMimic, AnimatedDrawings)
      {"kick", "kick", Side::kNone},
      {"kick (spin kick)", "kick", Side::kNone},
      {"jog", "run", Side::kNone},
      {"jump forward", "jump", Side::kNone},
      {"get up", "get_up", Side::kNone},
      {"crawl", "crawl", Side::kNone},
      {"dance (spin)", "dance", Side::kNone},
      {"walk (stealthy/slow)", "walk_slow", Side::kNone},
      {"jumping jacks", "jumping_jacks", Side::kNone},
      // CMU 135 (keijiro/CMUMocap labels.json): whole kata, not segmented
      {"martial arts kata (punches, kicks, blocks mixed)", "karate", Side::kNone},
  };
  for (const auto& e : kEntries)
    if (name == e.name) {
      ClipLabel l;
      l.source = source;
      l.actions.push_back({e.action, e.side, 0});
      *label = l;
      return true;
    }
  return false;
}

}  // namespace stmc::data
