#include "data/captions.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <set>
#include <sstream>

#include "core/file_util.h"
#include "data/clip_labels.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;
using data::Side;

namespace {

std::vector<std::string> words(const std::string& s) {
  std::vector<std::string> w;
  std::string cur;
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      cur += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!cur.empty()) {
      w.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) w.push_back(cur);
  return w;
}

bool has_word(const std::string& text, const std::string& word) {
  for (const auto& w : words(text))
    if (w == word) return true;
  return false;
}

constexpr BodyPartSet kLeftArm = body_part_bit(BodyPart::kLeftArm);
constexpr BodyPartSet kRightArm = body_part_bit(BodyPart::kRightArm);
constexpr BodyPartSet kLegs = body_part_bit(BodyPart::kLegs);
constexpr BodyPartSet kHead = body_part_bit(BodyPart::kHead);
constexpr BodyPartSet kSpine = body_part_bit(BodyPart::kSpine);

}  // namespace

TEST(Captions, VerbInflection) {
  EXPECT_EQ(data::verb_third_person("walk"), "walks");
  EXPECT_EQ(data::verb_third_person("punch"), "punches");
  EXPECT_EQ(data::verb_third_person("carry"), "carries");
  EXPECT_EQ(data::verb_third_person("stay"), "stays");
  EXPECT_EQ(data::verb_third_person("jog"), "jogs");
  EXPECT_EQ(data::verb_gerund("walk"), "walking");
  EXPECT_EQ(data::verb_gerund("run"), "running");
  EXPECT_EQ(data::verb_gerund("wave"), "waving");
  EXPECT_EQ(data::verb_gerund("lie"), "lying");
  EXPECT_EQ(data::verb_gerund("see"), "seeing");
  EXPECT_EQ(data::verb_gerund("hop"), "hopping");
}

// Every template renders in every voice and applicable side with no placeholder left.
TEST(Captions, EveryTemplateRenders) {
  const auto all = data::render_all_templates();
  EXPECT_GT(all.size(), 300u);
  for (const auto& s : all) {
    EXPECT_EQ(s.find_first_of("[]{}"), std::string::npos) << s;
    EXPECT_FALSE(s.empty());
    EXPECT_EQ(s.find("  "), std::string::npos) << s;
  }
  std::printf("[ captions] %zu rendered templates\n", all.size());
  // Every action of the catalogue makes captions for some side.
  for (const auto& a : data::caption_actions()) {
    int made = 0;
    for (Side s : {Side::kNone, Side::kLeft, Side::kRight}) {
      data::ClipLabel l;
      l.actions = {{a, s, 90}};
      try {
        made += static_cast<int>(data::make_captions(l, 1, 3).size());
      } catch (const Error&) {
      }
    }
    EXPECT_GT(made, 0) << a;
  }
}

TEST(Captions, SideWordsMatchBodyParts) {
  for (Side s : {Side::kLeft, Side::kRight, Side::kBoth}) {
    for (const char* action : {"wave", "raise", "point", "punch"}) {
      data::ClipLabel l;
      l.actions = {{action, s}};
      const auto caps = data::make_captions(l, 7, 8);
      ASSERT_GE(caps.size(), 3u) << action;
      for (const auto& c : caps) {
        if (s == Side::kLeft) {
          EXPECT_TRUE(has_word(c.text, "left")) << c.text;
          EXPECT_FALSE(has_word(c.text, "right")) << c.text;
          EXPECT_EQ(c.parts, kLeftArm) << c.text;
        } else if (s == Side::kRight) {
          EXPECT_TRUE(has_word(c.text, "right")) << c.text;
          EXPECT_FALSE(has_word(c.text, "left")) << c.text;
          EXPECT_EQ(c.parts, kRightArm) << c.text;
        } else {
          EXPECT_TRUE(has_word(c.text, "both")) << c.text;
          EXPECT_EQ(c.parts, kLeftArm | kRightArm) << c.text;
        }
      }
    }
  }
  // Kicks name a foot and use the legs only, whatever the side.
  data::ClipLabel kick;
  kick.actions = {{"kick", Side::kLeft}};
  for (const auto& c : data::make_captions(kick, 3, 4)) {
    EXPECT_TRUE(has_word(c.text, "foot")) << c.text;
    EXPECT_EQ(c.parts, kLegs);
  }
}

TEST(Captions, DeterministicAndVaried) {
  const auto label = data::bandai_label("dataset-1_walk_happy_001");
  const auto a = data::make_captions(label, 42, 6);
  const auto b = data::make_captions(label, 42, 6);
  const auto c = data::make_captions(label, 43, 6);
  ASSERT_EQ(a.size(), 6u);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].text, b[i].text);
  bool differs = false;
  for (size_t i = 0; i < a.size(); ++i) differs = differs || a[i].text != c[i].text;
  EXPECT_TRUE(differs);
  std::set<std::string> distinct;
  int styled = 0;
  for (const auto& x : a) {
    distinct.insert(x.text);
    EXPECT_EQ(x.parts, kLegs);
    for (const char* w : {"happily", "cheerfully", "happy", "cheerful"})
      styled += has_word(x.text, w);
  }
  EXPECT_EQ(distinct.size(), 6u);
  EXPECT_GT(styled, 0);
}

TEST(Captions, RealLabels) {
  {
    const auto l = data::bandai_label("dataset-2_wave-left-hand_exhausted_012");
    ASSERT_EQ(l.actions.size(), 1u);
    EXPECT_EQ(l.actions[0].action, "wave");
    EXPECT_EQ(l.actions[0].side, Side::kLeft);
    EXPECT_EQ(l.style, "tired");
    EXPECT_EQ(data::label_body_parts(l), kLeftArm);
  }
  {
    const auto l = data::bandai_label("dataset-1_bow_not-confident_003");
    EXPECT_EQ(data::label_body_parts(l), kHead | kSpine);
    for (const auto& c : data::make_captions(l, 1, 5))
      EXPECT_NE(c.text.find("bow"), std::string::npos);
  }
  EXPECT_THROW(data::bandai_label("dataset-1_fly_happy_001"), Error);
  EXPECT_THROW(data::bandai_label("walk.bvh"), Error);
  {
    const auto l = data::accad_label("Male1_C20_Run2Jump2Walk");
    ASSERT_EQ(l.actions.size(), 3u);
    EXPECT_EQ(l.actions[0].action, "run");
    EXPECT_EQ(l.actions[1].action, "jump");
    EXPECT_EQ(l.actions[2].action, "walk");
    EXPECT_EQ(data::label_body_parts(l), kLegs | kSpine);
    const auto caps = data::make_captions(l, 5, 4);
    ASSERT_FALSE(caps.empty());
    EXPECT_NE(caps[0].text.find("then"), std::string::npos) << caps[0].text;
  }
  {
    const auto l = data::accad_label("Male1_B11_WalkTurnLeft135");
    ASSERT_EQ(l.actions.size(), 1u);
    EXPECT_EQ(l.actions[0].action, "walk_turn");
    EXPECT_EQ(l.actions[0].side, Side::kLeft);
    EXPECT_EQ(l.actions[0].degrees, 135);
  }
  {
    const auto l = data::accad_label("Male1_C09_RunBackTurnRunForward");
    ASSERT_EQ(l.actions.size(), 3u);
    EXPECT_EQ(l.actions[0].action, "run_backwards");
    EXPECT_EQ(l.actions[1].action, "turn_around");
    EXPECT_EQ(l.actions[2].action, "run");
  }
  {
    const auto l = data::accad_label("Male1_B6_WalkBackwards");
    ASSERT_EQ(l.actions.size(), 1u);
    EXPECT_EQ(l.actions[0].action, "walk_backwards");
  }
  {
    const auto l = data::accad_label("Male1_A5_PickUpBox");
    ASSERT_EQ(l.actions.size(), 1u);
    EXPECT_EQ(l.actions[0].action, "pick_up");
    EXPECT_EQ(data::label_body_parts(l), kLegs | kSpine | kLeftArm | kRightArm);
  }
  {
    const auto l = data::cmu_label("slow walk", {"A person walks slowly forward."});
    ASSERT_EQ(l.actions.size(), 1u);
    EXPECT_EQ(l.actions[0].action, "walk_slow");
    const auto caps = data::make_captions(l, 1, 4);
    EXPECT_EQ(caps[0].text, "a person walks slowly forward");
  }
  {
    const auto l = data::cmu_label("basketball - forward dribble", {});
    EXPECT_EQ(data::label_body_parts(l), kAllBodyParts);
    EXPECT_EQ(data::make_captions(l, 1, 4).size(), 1u);
  }
  const auto idle = data::reactidle_label("genuine");
  EXPECT_EQ(idle.actions[0].action, "stand");
  EXPECT_THROW(data::reactidle_label("other"), Error);
}

// The words of the paper's atomic texts whose actions our data covers all occur in the
// captions, so the text encoder has seen them in training.
TEST(Captions, CoverAtomicTextPhrasing) {
  const std::set<std::string> covered_verbs = {"walk",  "run", "jogs",  "turn",  "wave",
                                               "raise", "bow", "pick",  "punch", "kick",
                                               "jump",  "hop", "point", "squat", "look"};
  std::set<std::string> vocab;
  for (const auto& s : data::render_all_templates())
    for (const auto& w : words(s)) vocab.insert(w);
  std::istringstream in(core::read_file(test::golden_path("mtt/texts.txt")));
  std::string line;
  int checked = 0;
  while (std::getline(in, line)) {
    const std::string text = line.substr(0, line.find('#'));
    const auto w = words(text);
    bool covered = false;
    for (const auto& x : w) covered = covered || covered_verbs.count(x) > 0;
    if (!covered) continue;
    for (const auto& x : w) EXPECT_TRUE(vocab.count(x)) << "'" << x << "' of '" << text << "'";
    ++checked;
  }
  std::printf("[ captions] %d atomic texts of covered actions checked\n", checked);
  EXPECT_GE(checked, 30);
}

TEST(Captions, DetectsActiveArm) {
  Motion m;
  m.n_frames = 20;
  m.fps = 20;
  m.joints.assign(20 * 24 * 3, 0.0);
  for (int t = 0; t < 20; ++t) {
    double* q = &m.joints[t * 72];
    q[3 * 16 + 0] = 0.2;
    q[3 * 17 + 0] = -0.2;
    q[3 * 16 + 2] = q[3 * 17 + 2] = 1.4;
    q[3 * 20 + 0] = 0.3;
    q[3 * 20 + 2] = 1.0;  // left wrist hangs
    q[3 * 21 + 0] = -0.3 + 0.1 * std::sin(t);
    q[3 * 21 + 2] = 1.7;  // right wrist up and waving
  }
  EXPECT_EQ(data::detect_active_arms(m), Side::kRight);
  auto l = data::bandai_label("dataset-1_bye_happy_001");
  data::resolve_unknown_sides(&l, m);
  EXPECT_EQ(l.actions[0].side, Side::kRight);
  EXPECT_EQ(data::label_body_parts(l), kRightArm);
}
