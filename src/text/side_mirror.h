// The left/right mirror of a prompt's text: the words that name a side or a turning sense swap,
// so that the text describes the mirrored motion (motion/mirroring.h). Used for the training
// captions of mirrored clips (data::mirror_caption) and by the sampler's mirror averaging
// (docs/composition.md). Everything else in the text is kept byte for byte.
#pragma once

#include <string>

namespace stmc::text {

// Words are maximal runs of ASCII letters, matched case-insensitively; a replacement keeps the
// case pattern of the word it replaces (all lower, all upper, or capitalised):
//   left <-> right, leftward(s) <-> rightward(s), clockwise <-> counterclockwise /
//   anticlockwise; "counter-clockwise", "counter clockwise", "anti-clockwise" -> "clockwise".
// Mirroring twice gives back the text for every form except the hyphenated and spaced
// counter-clockwise forms and "anticlockwise", which come back as "counterclockwise".
std::string mirror_side_words(const std::string& text);

}  // namespace stmc::text
