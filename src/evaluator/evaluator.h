// The trained evaluator as the benchmark runner uses it: a model file in, embeddings out. No
// torch types here (pimpl). File format (safetensors): the network's parameters under their
// module names, `motion_normalizer.{mean,std}` F32 [205] (the dataset's statistics),
// `text_vocab.{words,vectors}` (the GloVe subset the captions use), metadata
// `stmc.kind = "text-motion-evaluator"` and `stmc.evaluator.config` (JSON).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "eval/retrieval_metrics.h"

namespace stmc::evaluator {

inline constexpr const char* kEvaluatorKind = "text-motion-evaluator";
inline constexpr const char* kShippedEvaluator = "models/evaluator.safetensors";

class Evaluator {
 public:
  // Errors name the file and the tensor.
  static Evaluator load(const std::string& path);
  Evaluator(Evaluator&&) noexcept;
  Evaluator& operator=(Evaluator&&) noexcept;
  ~Evaluator();

  int dim() const;
  // Raw (unnormalized) 205-d feature windows, each [T_i, 205] with T_i >= 1, as float rows.
  // Batched by length; unit-length embeddings [N, E].
  eval::Embeddings embed_motions(const std::vector<std::vector<float>>& windows) const;
  eval::Embeddings embed_texts(const std::vector<std::string>& texts) const;
  // Words of `text` the vocabulary lacks (for a warning).
  std::vector<std::string> unknown_words(const std::string& text) const;

  struct Impl;

 private:
  explicit Evaluator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The shipped evaluator: env STMC_EVALUATOR, else models/evaluator.safetensors (as
// default_generator_model()).
std::string default_evaluator_model();

}  // namespace stmc::evaluator
