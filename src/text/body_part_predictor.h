// Body parts of a prompt text, predicted offline (issue 4 item 8; docs/bodyparts.md). The paper
// labels each prompt's body parts with an LLM; we use a small model over GloVe word vectors:
//
//   features  x = [mean, max] of the 100-d GloVe vectors of the text's known tokens, side words
//             (left/right/both) left out                                             // [200]
//   model     four logistic regressions p = sigmoid(W x + b)  ->  [any arm, legs, head, spine]
//   sides     the rule layer (text/arm_side_rules.h) splits "any arm" into left / right / both
//   decision  a part is on when p >= 0.5; if none is, the most probable part alone.
//
// Trained in plain C++ (full-batch Adam from zero weights on binary cross-entropy + L2: no
// randomness, so the same data gives the same bytes) on labelled texts: the dataset's captions
// and the caption catalogue's rendered templates (data/body_part_training.h). Stored with the
// vocabulary words it needs (F16 vectors) under a name prefix, so it can live in its own file
// (models/bodyparts.safetensors) or inside a model file.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "stmc/body_parts.h"
#include "text/arm_side_rules.h"
#include "text/word_vectors.h"

namespace stmc::io {
class SafeTensors;
}

namespace stmc::text {

struct LabelledText {
  std::string text;
  BodyPartSet parts = 0;
};

struct BodyPartPrediction {
  BodyPartSet parts = 0;
  std::array<float, kNumBodyParts> prob{};  // per part, in BodyPart order
  float p_arm = 0;                          // the model's "an arm is involved"
  ArmSide side = ArmSide::kUnspecified;     // the rule layer's verdict
  std::vector<std::string> unknown;         // tokens not in the stored vocabulary
};

struct BodyPartTrainOptions {
  int epochs = 2000;
  double learning_rate = 0.05;  // Adam
  double l2 = 1e-4;             // on W, per example-averaged loss
  int vocab_top = 6000;         // most frequent GloVe words kept besides the training tokens
};

struct BodyPartTrainReport {
  int examples = 0;
  int vocabulary = 0;
  double final_loss = 0;                // mean BCE over the four outputs
  double train_exact = 0;               // exact-set agreement on the training texts
  std::vector<std::string> oov_tokens;  // training tokens GloVe lacks (sorted, unique)
};

class BodyPartPredictor {
 public:
  static constexpr int kOutputs = 4;  // any arm, legs, head, spine

  BodyPartPredictor() = default;

  // Throws Error(kInvalidInput) when `data` is empty or a label has no body part.
  static BodyPartPredictor train(const std::vector<LabelledText>& data, const WordVectors& glove,
                                 const BodyPartTrainOptions& options = {},
                                 BodyPartTrainReport* report = nullptr);

  BodyPartPrediction predict(const std::string& text) const;
  bool empty() const { return weight_.empty(); }
  const WordVectors& vocabulary() const { return vocab_; }

  // Tensors "<prefix>.weight" F32 [4, 2*dim], "<prefix>.bias" F32 [4], "<prefix>.words" U8
  // (words joined by '\n'), "<prefix>.vectors" F16 [N, dim].
  void add_to(io::SafeTensors* st, const std::string& prefix = "bodyparts") const;
  static bool present(const io::SafeTensors& st, const std::string& prefix = "bodyparts");
  // Throws Error(kFormat) naming the tensor when one is missing or has the wrong shape.
  static BodyPartPredictor from(const io::SafeTensors& st, const std::string& prefix = "bodyparts");
  void save(const std::string& path) const;  // atomic
  static BodyPartPredictor load(const std::string& path);

 private:
  // [2 * dim] features of the tokens; `unknown` gets the OOV tokens.
  std::vector<float> features(const std::vector<std::string>& tokens,
                              std::vector<std::string>* unknown) const;

  WordVectors vocab_;
  std::vector<float> weight_;  // [4, 2 * dim]
  std::vector<float> bias_;    // [4]
};

// The set of a label's parts as the four model targets.
std::array<float, BodyPartPredictor::kOutputs> body_part_targets(BodyPartSet parts);

}  // namespace stmc::text
