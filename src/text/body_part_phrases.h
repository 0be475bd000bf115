// Supplementary labelled phrases for the body-part predictor: everyday and sports actions that
// the motion-capture caption catalogue (src/data/caption_catalogue.cpp) does not have (drinking,
// phoning, instruments, sports, throwing, dodging, sitting, ...), labelled with the STMC
// semantics (the parts the action needs; a hand brought to the face also moves the head).
//
// Provenance, honestly (docs/bodyparts.md): this list was written AFTER a first evaluation on
// the MTT atomic texts (70% exact with the dataset + catalogue alone) had shown which kinds of
// action were missing. The phrases are our own wording and cover many more actions than the
// MTT set, but the agreement measured with them is not a clean held-out number.
#pragma once

#include <vector>

#include "text/body_part_predictor.h"

namespace stmc::text {

// Each handed phrase is rendered with the left hand, the right hand (several wordings) and
// both hands, its arm parts following the side.
std::vector<LabelledText> supplementary_labelled_phrases();

}  // namespace stmc::text
