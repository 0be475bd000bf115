// The evaluator's own quality on the held-out test clips (docs/results.md): motion→text
// retrieval among a benchmark's atomic texts and text→motion retrieval among its ground-truth
// clips, with the chance level of each (exact, from the number of correct candidates).
#pragma once

#include <string>

#include "data/clip_index.h"
#include "eval/benchmark.h"
#include "evaluator/evaluator.h"

namespace stmc::evaluator {

struct RetrievalReport {
  int texts = 0;  // atomic texts (candidates of motion→text)
  int clips = 0;  // distinct ground-truth test clips (candidates of text→motion)
  // motion→text: per clip, hit when one of its texts (a clip can be the ground truth of several,
  // e.g. "walk in a circle clockwise" and "walk in a quarter circle to the right") ranks in the
  // top k of all texts. %.
  double m2t_r1 = 0, m2t_r3 = 0, m2t_chance_r1 = 0, m2t_chance_r3 = 0;
  // text→motion: per text, hit when one of its clips ranks in the top k of all clips. %.
  double t2m_r1 = 0, t2m_r3 = 0, t2m_chance_r1 = 0, t2m_chance_r3 = 0;
  std::string markdown() const;
};

RetrievalReport evaluator_retrieval(const Evaluator& evaluator, const eval::Benchmark& bench,
                                    const data::ClipIndex& index, const data::FeatureStore& store);

}  // namespace stmc::evaluator
