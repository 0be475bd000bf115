#include "text/body_part_predictor.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "core/file_util.h"
#include "data/body_part_training.h"
#include "io/safetensors.h"
#include "stmc/error.h"
#include "test_support.h"
#include "text/body_part_fill.h"
#include "text/tokenizer.h"

using namespace stmc;
using text::ArmSide;

namespace {

constexpr BodyPartSet kL = 1, kR = 2, kG = 4, kH = 8, kS = 16;

// A tiny GloVe fixture: action words point along their own axis, so the labels are learnable
// from a handful of texts; function words and side words share one direction.
text::WordVectors tiny_glove() {
  const char* rows[] = {
      "walk 1 0 0 0 0 0.1",      "run 0.9 0 0 0 0 0.2",   "forward 0.3 0 0 0 0 0.5",
      "wave 0 1 0 0 0 0.1",      "raise 0 0.9 0 0 0 0.2", "hand 0 0.6 0 0 0 0.1",
      "hands 0 0.6 0 0 0.1 0.1", "arm 0 0.7 0 0 0 0.1",   "bow 0 0 1 0 0 0.1",
      "nod 0 0 0 1 0 0.1",       "the 0 0 0 0 0 1",       "with 0 0 0 0 0 0.9",
      "and 0 0 0 0 0 0.8",       "left 0 0 0 0 0.5 0.5",  "right 0 0 0 0 -0.5 0.5",
      "both 0 0 0 0 0 0.7"};
  std::string s;
  for (const char* r : rows) s += std::string(r) + "\n";
  return text::WordVectors::parse(s, "tiny");
}

std::vector<text::LabelledText> tiny_data() {
  return {{"walk forward", kG},
          {"run", kG},
          {"run forward", kG},
          {"walk", kG},
          {"wave the left hand", kL},
          {"wave the right hand", kR},
          {"wave with both hands", kL | kR},
          {"raise the left arm", kL},
          {"raise the right arm", kR},
          {"bow", kH | kS},
          {"nod", kH},
          {"walk and wave the right hand", kG | kR}};
}

text::BodyPartPredictor tiny_model() {
  text::BodyPartTrainOptions o;
  o.epochs = 400;
  o.learning_rate = 0.1;
  o.vocab_top = 100;
  return text::BodyPartPredictor::train(tiny_data(), tiny_glove(), o);
}

}  // namespace

TEST(ArmSideRules, SideWordsAttachToArmWords) {
  auto side = [](const char* t) { return text::arm_side_of(text::tokenize(t)); };
  EXPECT_EQ(side("wave the left hand"), ArmSide::kLeft);
  EXPECT_EQ(side("raise his right arm"), ArmSide::kRight);
  EXPECT_EQ(side("raise both hands"), ArmSide::kBoth);
  EXPECT_EQ(side("clap the left and right hands"), ArmSide::kBoth);
  EXPECT_EQ(side("raise the hands"), ArmSide::kBoth);
  EXPECT_EQ(side("a left-handed wave"), ArmSide::kLeft);
  // Side words that name a direction or a foot say nothing about the arms.
  EXPECT_EQ(side("turn left on the right foot"), ArmSide::kUnspecified);
  EXPECT_EQ(side("turn right and wave the left hand"), ArmSide::kLeft);
  EXPECT_EQ(side("wave"), ArmSide::kUnspecified);
  EXPECT_EQ(text::arm_bits(ArmSide::kUnspecified), kL | kR);
}

TEST(BodyPartPredictor, LearnsTinySetAndRespectsLeftRight) {
  const auto m = tiny_model();
  const auto left = m.predict("wave the left hand");
  const auto right = m.predict("wave the right hand");
  EXPECT_EQ(left.parts, kL);
  EXPECT_EQ(right.parts, kR);
  EXPECT_NE(left.parts, right.parts);
  EXPECT_GT(left.prob[0], 0.5f);
  EXPECT_EQ(left.prob[1], 0.f);
  EXPECT_EQ(m.predict("walk forward").parts, kG);
  EXPECT_EQ(m.predict("bow").parts, kH | kS);
  // Unseen combinations: the side comes from the words, the arm from the model.
  EXPECT_EQ(m.predict("raise the left hand").parts, kL);
  EXPECT_EQ(m.predict("run and raise the left arm").parts, kG | kL);
  // Unknown words are reported, not fatal.
  const auto u = m.predict("zorble");
  EXPECT_EQ(u.unknown, std::vector<std::string>{"zorble"});
  EXPECT_NE(u.parts, 0);
}

TEST(BodyPartPredictor, TrainingIsDeterministic) {
  io::SafeTensors a, b;
  tiny_model().add_to(&a);
  tiny_model().add_to(&b);
  EXPECT_EQ(a.serialize(), b.serialize());
}

TEST(BodyPartPredictor, RejectsBadTrainingData) {
  EXPECT_THROW(text::BodyPartPredictor::train({}, tiny_glove()), Error);
  EXPECT_THROW(text::BodyPartPredictor::train({{"walk", 0}}, tiny_glove()), Error);
  EXPECT_THROW(text::BodyPartPredictor().predict("walk"), Error);
}

TEST(BodyPartPredictor, SaveLoadRoundTrip) {
  const auto m = tiny_model();
  const std::string path = test::temp_dir("bodyparts_rt") + "/bp.safetensors";
  m.save(path);
  const auto back = text::BodyPartPredictor::load(path);
  EXPECT_EQ(back.vocabulary().words(), m.vocabulary().words());
  for (const auto& e : tiny_data()) {
    const auto p = m.predict(e.text), q = back.predict(e.text);
    EXPECT_EQ(p.parts, q.parts) << e.text;
    for (int i = 0; i < kNumBodyParts; ++i) EXPECT_FLOAT_EQ(p.prob[i], q.prob[i]) << e.text;
  }
  // Embedded in another file under its own prefix, next to other tensors.
  io::SafeTensors st;
  st.add("other", io::TensorData::from_f32({1}, {1.f}));
  m.add_to(&st, "text.bodyparts");
  const auto st2 = io::SafeTensors::parse(st.serialize(), "embedded");
  EXPECT_TRUE(text::BodyPartPredictor::present(st2, "text.bodyparts"));
  EXPECT_FALSE(text::BodyPartPredictor::present(st2));
  EXPECT_EQ(
      text::BodyPartPredictor::from(st2, "text.bodyparts").predict("wave the right hand").parts,
      kR);
  // A broken file is named in the error.
  io::SafeTensors bad;
  bad.add("bodyparts.weight", io::TensorData::from_f32({4, 3}, std::vector<float>(12)));
  bad.add("bodyparts.bias", io::TensorData::from_f32({4}, std::vector<float>(4)));
  bad.add("bodyparts.words", io::TensorData::from_u8({1}, {'a'}));
  bad.add("bodyparts.vectors", io::TensorData::from_f32({1, 6}, std::vector<float>(6)));
  EXPECT_THROW(text::BodyPartPredictor::from(bad), Error);
}

TEST(BodyPartFill, FillsOnlyEmptyIntervalsAndNamesTheLine) {
  const auto m = tiny_model();
  auto tls = parse_timelines(
      "walk forward # 0 # 4 # legs\nwave the left hand # 0 # 2\nwave the right hand # 2 # 4 # "
      "spine\nbow # 4 # 6\n",
      "t.txt");
  ASSERT_EQ(tls.size(), 1u);
  auto& tl = tls[0];
  const auto notes = text::fill_missing_body_parts(tl, m);
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_EQ(tl.intervals[0].bodyparts, kG);
  EXPECT_EQ(tl.intervals[1].bodyparts, kL);
  EXPECT_EQ(tl.intervals[2].bodyparts, kS);  // the user's choice stays
  EXPECT_EQ(tl.intervals[3].bodyparts, kH | kS);
  EXPECT_NE(notes[0].find(":2"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("'wave the left hand'"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("left arm (p="), std::string::npos) << notes[0];
  EXPECT_EQ(notes[0].find("right arm"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find(":4"), std::string::npos) << notes[1];
  // A second call has nothing left to fill.
  EXPECT_TRUE(text::fill_missing_body_parts(tl, m).empty());
}

TEST(BodyPartTraining, ReadsLabelledTextsAndRejectsBadLines) {
  const std::string dir = test::temp_dir("bodyparts_texts");
  {
    std::ofstream(dir + "/ok.txt") << "walk forwards # legs\n\nbow # head # spine\n";
    std::ofstream(dir + "/bad.txt") << "walk # legs\nwave # left elbow\n";
  }
  const auto v = data::read_labelled_texts(dir + "/ok.txt");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[1].text, "bow");
  EXPECT_EQ(v[1].parts, kH | kS);
  try {
    data::read_labelled_texts(dir + "/bad.txt");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:2"), std::string::npos) << e.what();
  }
}

TEST(BodyPartTraining, DatasetTextsSplitByClipAndSkipFreeText) {
  const std::string dir = test::temp_dir("bodypart_dataset");
  const auto write = [&](const std::string& index) {
    core::write_file_atomic(dir + "/index.json", index);
  };
  write(R"({"clips": [
    {"id": "a", "split": "train", "offset": 0, "n_frames": 5, "actions": ["wave"],
     "captions": [{"text": "wave with the left hand", "parts": ["left arm"]},
                  {"text": "walk and wave", "parts": ["legs", "left arm"]}]},
    {"id": "b", "split": "test", "offset": 5, "n_frames": 5, "actions": ["walk"],
     "captions": [{"text": "walk", "parts": ["legs"]}]},
    {"id": "c", "split": "train", "offset": 10, "n_frames": 5,
     "captions": [{"text": "dance - pirouette", "parts": ["legs"]}]}]})");
  const auto ds = stmc::data::dataset_labelled_texts(dir);
  ASSERT_EQ(ds.train.size(), 2u);
  ASSERT_EQ(ds.held_out.size(), 1u);
  EXPECT_EQ(ds.skipped_free_text, 1);  // clip c has no parsed action
  EXPECT_EQ(ds.train[1].text, "walk and wave");
  EXPECT_EQ(ds.train[1].parts, stmc::body_part_bit(stmc::BodyPart::kLegs) |
                                   stmc::body_part_bit(stmc::BodyPart::kLeftArm));
  write(R"({"clips": [{"id": "a", "split": "train", "offset": 0, "n_frames": 5,
    "actions": ["wave"], "captions": [{"text": "wave"}]}]})");
  try {
    stmc::data::dataset_labelled_texts(dir);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("names no body parts"), std::string::npos) << e.what();
  }
}

TEST(BodyPartTraining, CatalogueTextsAreLabelledAndMirrored) {
  const auto v = data::catalogue_labelled_texts(1, 4, 20);
  ASSERT_FALSE(v.empty());
  int left = 0, right = 0;
  for (const auto& e : v) {
    EXPECT_NE(e.parts, 0) << e.text;
    const auto side = text::arm_side_of(text::tokenize(e.text));
    if (side == ArmSide::kLeft && e.parts == kL) ++left;
    if (side == ArmSide::kRight && e.parts == kR) ++right;
  }
  EXPECT_GT(left, 0);
  EXPECT_EQ(left, right);  // every caption has its mirror
  EXPECT_EQ(v.size(), data::catalogue_labelled_texts(1, 4, 20).size());
}

// Regression test of the shipped file (not a training run): models/bodyparts.safetensors on the
// paper's 60 hand-labelled atomic texts.
TEST(BodyPartPredictor, ShippedModelAgreesWithHandLabels) {
  const std::string texts = test::golden_path("mtt/texts.txt");
  ASSERT_TRUE(std::ifstream(texts)) << texts << " is missing: the golden copy of MTT's texts.txt";
  const auto m =
      text::BodyPartPredictor::load(test::source_dir() + "/models/bodyparts.safetensors");
  const auto v = data::read_labelled_texts(texts);
  ASSERT_GE(v.size(), 50u);
  int exact = 0;
  for (const auto& e : v) exact += m.predict(e.text).parts == e.parts;
  std::printf("[ golden  ] %d / %zu atomic texts with the exact hand-labelled body parts\n", exact,
              v.size());
  EXPECT_GE(exact, static_cast<int>(0.9 * static_cast<double>(v.size()) + 0.999));
}
