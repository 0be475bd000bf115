// The text–motion evaluator network (TMR-like, spec §10 "TMR model" in spirit): a motion
// encoder over normalized 205-d features and a text encoder over GloVe word vectors, each a small
// transformer with a masked mean pool, projected into one L2-normalized embedding space and
// trained contrastively (evaluator_training.h). libtorch; only src/evaluator/ includes it.
#pragma once

#include <torch/torch.h>

#include <string>

namespace stmc::evaluator {

struct EvaluatorConfig {
  int latent = 64;  // transformer width D
  int motion_layers = 2;
  int text_layers = 1;
  int heads = 4;
  int ff = 128;
  int motion_pool = 4;   // frames averaged into one motion token (20 fps -> 5 tokens/s)
  int embed = 64;        // embedding size E
  int word_dim = 100;    // GloVe vector size
  int max_words = 16;    // text tokens kept
  int max_frames = 200;  // longest motion window at training (10 s at 20 fps)
  int max_positions = 1024;
  double dropout = 0.1;
  double temperature = 0.1;  // InfoNCE τ

  std::string to_json() const;
  static EvaluatorConfig from_json(const std::string& text, const std::string& where);
};

// Sinusoidal positions [n, d] (the transformer's, float32).
torch::Tensor sinusoidal_table(int n, int d);

// Tokens [B, L, in] + valid mask [B, L] (bool) -> embeddings [B, E], unit length.
class SequenceEncoderImpl : public torch::nn::Module {
 public:
  // `pool` consecutive steps are averaged (masked) into one token after the input projection.
  SequenceEncoderImpl(int in_dim, const EvaluatorConfig& c, int layers, int pool);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);

 private:
  torch::nn::Linear input_{nullptr}, output_{nullptr};
  torch::nn::TransformerEncoder encoder_{nullptr};
  torch::nn::LayerNorm norm_{nullptr};
  torch::Tensor pe_;  // [max_positions, D], not a parameter
  int pool_ = 1;
};
TORCH_MODULE(SequenceEncoder);

class EvaluatorNetImpl : public torch::nn::Module {
 public:
  explicit EvaluatorNetImpl(const EvaluatorConfig& c);
  // x [B, L, 205] normalized features, mask [B, L] -> [B, E].
  torch::Tensor encode_motion(const torch::Tensor& x, const torch::Tensor& mask);
  // words [B, K, 100] GloVe vectors (zero for unknown words), mask [B, K] -> [B, E].
  torch::Tensor encode_text(const torch::Tensor& words, const torch::Tensor& mask);
  const EvaluatorConfig& config() const { return config_; }

 private:
  EvaluatorConfig config_;
  SequenceEncoder motion_{nullptr}, text_{nullptr};
};
TORCH_MODULE(EvaluatorNet);

}  // namespace stmc::evaluator
