// Reading and writing the evaluator's model file (format in evaluator.h). libtorch.
#pragma once

#include <string>
#include <vector>

#include "evaluator/evaluator_net.h"
#include "text/word_vectors.h"

namespace stmc::evaluator {

struct EvaluatorFile {
  EvaluatorConfig config;
  EvaluatorNet net{nullptr};
  std::vector<double> mean, std;  // [205] motion normalizer
  text::WordVectors vocab;
};

// Atomic write (temp file + rename). Parameters are stored as F32.
void save_evaluator(const std::string& path, const EvaluatorFile& f);
// The net is in eval mode. A missing or mis-shaped parameter is named.
EvaluatorFile load_evaluator(const std::string& path);

}  // namespace stmc::evaluator
