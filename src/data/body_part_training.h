// Labelled texts for the body-part predictor (docs/bodyparts.md, "Training data"):
//   - the captions of a built dataset (stmc data build: <dir>/index.json), with their clips'
//     body parts; captions of clips with no catalogued action (free text only, which the
//     dataset labels "all parts" by default, not by reading them) are left out;
//   - the caption catalogue rendered directly: every action, in every side it supports, and
//     random pairs of actions ("walk forward and then wave the left hand"), each with
//     make_captions()'s body parts; mirrored copies (mirror_caption) of each.
// Never the MTT atomic texts (the evaluation set).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "text/body_part_predictor.h"

namespace stmc::data {

struct DatasetTexts {
  std::vector<text::LabelledText> train;     // clips of split "train"
  std::vector<text::LabelledText> held_out;  // clips of split "val" / "test"
  int skipped_free_text = 0;                 // captions of clips with no catalogued action
};

// Throws Error(kIo/kFormat) naming index.json and the field.
DatasetTexts dataset_labelled_texts(const std::string& data_dir);

// Deterministic in `seed`; `per_label` captions per (action, side) and per action pair.
std::vector<text::LabelledText> catalogue_labelled_texts(uint64_t seed, int per_label = 12,
                                                         int n_pairs = 600);

// Texts and labels de-duplicated (the same text with the same parts once), first-seen order.
std::vector<text::LabelledText> unique_labelled_texts(const std::vector<text::LabelledText>& v);

// Lines "text # body part # body part ..." (the MTT texts.txt format). Names are those of
// body_part_from_name(). Throws Error(kInvalidInput) naming the file and line.
std::vector<text::LabelledText> read_labelled_texts(const std::string& path);

}  // namespace stmc::data
