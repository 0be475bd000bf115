#include "text/word_vectors.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "core/file_util.h"
#include "data/captions.h"
#include "io/safetensors.h"
#include "stmc/error.h"
#include "test_support.h"
#include "text/tokenizer.h"

using namespace stmc;

namespace {

// A tiny GloVe-format fixture: word i has vector (i, i + 0.5, -i).
std::string fixture() {
  const char* words[] = {"the", ",",     "an",  "person", "walk",  "wave",     "left", "hand",
                         "hop", "raise", "arm", "180",    "color", "organize", "box",  "jog"};
  std::string s;
  int i = 0;
  for (const char* w : words) {
    s += std::string(w) + " " + std::to_string(i) + " " + std::to_string(i + 0.5) + " " +
         std::to_string(-i) + "\n";
    ++i;
  }
  return s;
}

}  // namespace

TEST(WordVectors, ParsesAndLooksUp) {
  const auto wv = text::WordVectors::parse(fixture(), "fixture");
  EXPECT_EQ(wv.dim(), 3);
  EXPECT_EQ(wv.size(), 16);
  const int walk = wv.find("walk");
  ASSERT_EQ(walk, 4);
  EXPECT_FLOAT_EQ(wv.vector(walk)[1], 4.5f);
  // OOV normalisations (word_vectors.h): plural/verb endings, doubled consonant, possessive,
  // British spelling; the rest is unknown.
  EXPECT_EQ(wv.lookup("walks"), walk);
  EXPECT_EQ(wv.lookup("walking"), walk);
  EXPECT_EQ(wv.lookup("walked"), walk);
  EXPECT_EQ(wv.lookup("waving"), wv.find("wave"));
  EXPECT_EQ(wv.lookup("hopping"), wv.find("hop"));
  EXPECT_EQ(wv.lookup("person's"), wv.find("person"));
  EXPECT_EQ(wv.lookup("hands"), wv.find("hand"));
  EXPECT_EQ(wv.lookup("boxes"), wv.find("box"));
  EXPECT_EQ(wv.lookup("colour"), wv.find("color"));
  EXPECT_EQ(wv.lookup("organise"), wv.find("organize"));
  EXPECT_EQ(wv.lookup("jogs"), wv.find("jog"));
  EXPECT_EQ(wv.lookup("a"), wv.find("an"));
  EXPECT_EQ(wv.lookup("zebra"), text::kUnknownToken);
}

TEST(WordVectors, RejectsBadFilesByLine) {
  auto expect_format = [](const std::string& text, const std::string& needle) {
    try {
      text::WordVectors::parse(text, "bad.txt");
      FAIL() << "expected an error for " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kFormat);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_format("a 1 2 3\nb 1 2\n", "bad.txt:2");
  expect_format("a 1 2 3\nb 1 x 3\n", "bad.txt:2");
  expect_format("a 1 2 3\na 1 2 3\n", "duplicate word 'a'");
  expect_format("", "no word vectors");
}

TEST(WordVectors, ReadsXz) {
  const std::string dir = test::temp_dir("glove_xz");
  const std::string txt = dir + "/tiny.txt";
  core::write_file_atomic(txt, fixture());
  const std::string cmd = "xz -kf '" + txt + "'";
  if (std::system(cmd.c_str()) != 0) GTEST_SKIP() << "xz not installed";
  const auto a = text::WordVectors::load(txt + ".xz");
  const auto b = text::WordVectors::load(txt);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.words(), b.words());
  core::write_file_atomic(dir + "/broken.txt.xz", std::string("not xz at all"));
  EXPECT_THROW(text::WordVectors::load(dir + "/broken.txt.xz"), Error);
}

TEST(Tokenizer, Splits) {
  using V = std::vector<std::string>;
  EXPECT_EQ(text::tokenize("A person waves the Left-Hand."),
            (V{"a", "person", "waves", "the", "left", "hand"}));
  EXPECT_EQ(text::tokenize("turn 180 degrees, then run/jog!"),
            (V{"turn", "one", "hundred", "eighty", "degrees", "then", "run", "jog"}));
  EXPECT_EQ(text::tokenize("45 2000 12 7"),
            (V{"forty", "five", "two", "thousand", "twelve", "seven"}));
  EXPECT_EQ(text::tokenize("the person's arm"), (V{"the", "person's", "arm"}));
  EXPECT_EQ(text::tokenize("turn 90deg"), (V{"turn", "ninety", "deg"}));
  EXPECT_EQ(text::tokenize("  "), V{});
  EXPECT_EQ(text::tokenize("'quoted'"), (V{"quoted"}));
}

TEST(Tokenizer, EncodesWithMaskAndUnknowns) {
  const auto wv = text::WordVectors::parse(fixture());
  const auto enc = text::encode_text(wv, "A person waves the left zebra-hand", 16);
  ASSERT_EQ(enc.ids.size(), 7u);
  EXPECT_EQ(enc.ids[5], text::kUnknownToken);
  EXPECT_EQ(enc.unknown, std::vector<std::string>{"zebra"});
  std::vector<uint8_t> mask;
  const auto v = text::token_vectors(wv, enc, 10, &mask);
  ASSERT_EQ(v.size(), 30u);
  ASSERT_EQ(mask.size(), 10u);
  EXPECT_EQ(mask[6], 1);
  EXPECT_EQ(mask[7], 0);
  EXPECT_FLOAT_EQ(v[1 * 3 + 0], 3.0f);  // "person"
  EXPECT_FLOAT_EQ(v[5 * 3 + 1], 0.0f);  // unknown: zeros
  EXPECT_FLOAT_EQ(v[6 * 3 + 1], 7.5f);  // "hand"
  const auto cut = text::encode_text(wv, "a a a a", 2);
  EXPECT_TRUE(cut.truncated);
  EXPECT_EQ(cut.ids.size(), 2u);
}

TEST(Tokenizer, VocabularySubsetRoundTripsThroughSafetensors) {
  const auto wv = text::WordVectors::parse(fixture());
  std::vector<std::string> missing;
  const auto vocab = text::build_vocabulary(
      wv, {"a person walks", "raise the left arm", "moonwalk"}, 2, {"hops"}, &missing);
  // The captions' words (normalised), the extra word, the first 2 GloVe words minus ",".
  for (const char* w : {"an", "person", "walk", "raise", "the", "left", "arm", "hop"})
    EXPECT_NE(vocab.find(w), text::kUnknownToken) << w;
  EXPECT_EQ(vocab.find(","), text::kUnknownToken);
  EXPECT_EQ(vocab.find("wave"), text::kUnknownToken);
  EXPECT_EQ(missing, std::vector<std::string>{"moonwalk"});
  io::SafeTensors st;
  vocab.add_to(&st, "text");
  const auto back = text::WordVectors::from(io::SafeTensors::parse(st.serialize()), "text");
  ASSERT_EQ(back.words(), vocab.words());
  for (int i = 0; i < back.size(); ++i)
    for (int d = 0; d < 3; ++d) EXPECT_EQ(back.vector(i)[d], vocab.vector(i)[d]);
  EXPECT_EQ(back.vector(back.find("walk"))[0], 4.0f);
}
