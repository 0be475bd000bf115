#include "text/side_mirror.h"

#include <gtest/gtest.h>

using stmc::text::mirror_side_words;

TEST(SideMirror, SwapsSideWordsAndKeepsTheRest) {
  EXPECT_EQ(mirror_side_words("raise the left arm"), "raise the right arm");
  EXPECT_EQ(mirror_side_words("wave with the right hand"), "wave with the left hand");
  EXPECT_EQ(mirror_side_words("left and right hands up"), "right and left hands up");
  EXPECT_EQ(mirror_side_words("walk in a circle clockwise"), "walk in a circle counterclockwise");
  EXPECT_EQ(mirror_side_words("turn counterclockwise"), "turn clockwise");
  EXPECT_EQ(mirror_side_words("step leftwards, then rightward"), "step rightwards, then leftward");
  // Other words, punctuation, digits and non-ASCII bytes are kept byte for byte.
  EXPECT_EQ(mirror_side_words("walk forward 3 steps, café!"), "walk forward 3 steps, café!");
  EXPECT_EQ(mirror_side_words(""), "");
  // Whole words only: "lefty", "righteous", "bright", "cleft" are not side words.
  EXPECT_EQ(mirror_side_words("a bright lefty in a cleft"), "a bright lefty in a cleft");
}

TEST(SideMirror, KeepsTheCasePattern) {
  EXPECT_EQ(mirror_side_words("Left arm up"), "Right arm up");
  EXPECT_EQ(mirror_side_words("RIGHT HAND"), "LEFT HAND");
  EXPECT_EQ(mirror_side_words("Clockwise"), "Counterclockwise");
}

TEST(SideMirror, CounterClockwiseSpellings) {
  EXPECT_EQ(mirror_side_words("spin counter-clockwise"), "spin clockwise");
  EXPECT_EQ(mirror_side_words("spin counter clockwise now"), "spin clockwise now");
  EXPECT_EQ(mirror_side_words("spin anti-clockwise"), "spin clockwise");
  EXPECT_EQ(mirror_side_words("spin anticlockwise"), "spin clockwise");
  EXPECT_EQ(mirror_side_words("a counter top"), "a counter top");  // not followed by clockwise
}

TEST(SideMirror, TwiceIsTheIdentityOnCanonicalForms) {
  for (const char* s : {"raise the left arm while walking clockwise", "Right, LEFT, left!",
                        "turn around counterclockwise and wave the right hand", "jump"}) {
    EXPECT_EQ(mirror_side_words(mirror_side_words(s)), s) << s;
  }
}
