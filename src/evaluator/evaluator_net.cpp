#include "evaluator/evaluator_net.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "motion/smplrifke.h"
#include "stmc/error.h"

namespace stmc::evaluator {

std::string EvaluatorConfig::to_json() const {
  return nlohmann::json{{"latent", latent},
                        {"motion_layers", motion_layers},
                        {"text_layers", text_layers},
                        {"heads", heads},
                        {"ff", ff},
                        {"motion_pool", motion_pool},
                        {"embed", embed},
                        {"word_dim", word_dim},
                        {"max_words", max_words},
                        {"max_frames", max_frames},
                        {"max_positions", max_positions},
                        {"dropout", dropout},
                        {"temperature", temperature}}
      .dump();
}

EvaluatorConfig EvaluatorConfig::from_json(const std::string& text, const std::string& where) {
  EvaluatorConfig c;
  try {
    const auto j = nlohmann::json::parse(text);
    c.latent = j.at("latent");
    c.motion_layers = j.at("motion_layers");
    c.text_layers = j.at("text_layers");
    c.heads = j.at("heads");
    c.ff = j.at("ff");
    c.motion_pool = j.at("motion_pool");
    c.embed = j.at("embed");
    c.word_dim = j.at("word_dim");
    c.max_words = j.at("max_words");
    c.max_frames = j.at("max_frames");
    c.max_positions = j.at("max_positions");
    c.dropout = j.at("dropout");
    c.temperature = j.at("temperature");
  } catch (const nlohmann::json::exception& e) {
    throw Error(ErrorCode::kFormat, where + ": evaluator config: " + e.what());
  }
  if (c.motion_pool < 1) throw_format(where + ": evaluator config: motion_pool must be >= 1");
  if (c.latent < 1 || c.heads < 1 || c.latent % c.heads != 0 || c.embed < 1 || c.word_dim < 1)
    throw_format(where + ": evaluator config: latent must be a positive multiple of heads");
  return c;
}

torch::Tensor sinusoidal_table(int n, int d) {
  auto pos = torch::arange(n, torch::kFloat32).unsqueeze(1);  // [n, 1]
  auto div = torch::exp(torch::arange(0, d, 2, torch::kFloat32) * (-std::log(10000.0) / d));
  auto pe = torch::zeros({n, d});
  pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, 2)},
                torch::sin(pos * div));
  pe.index_put_(
      {torch::indexing::Slice(), torch::indexing::Slice(1, torch::indexing::None, 2)},
      torch::cos(pos * div).index({torch::indexing::Slice(), torch::indexing::Slice(0, d / 2)}));
  return pe;
}

SequenceEncoderImpl::SequenceEncoderImpl(int in_dim, const EvaluatorConfig& c, int layers, int pool)
    : pool_(pool) {
  input_ = register_module("input", torch::nn::Linear(in_dim, c.latent));
  auto layer = torch::nn::TransformerEncoderLayerOptions(c.latent, c.heads)
                   .dim_feedforward(c.ff)
                   .dropout(c.dropout)
                   .activation(torch::kGELU);
  encoder_ = register_module("encoder", torch::nn::TransformerEncoder(
                                            torch::nn::TransformerEncoderOptions(layer, layers)));
  norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({c.latent})));
  output_ = register_module("output", torch::nn::Linear(c.latent, c.embed));
  pe_ = sinusoidal_table(c.max_positions, c.latent);
}

torch::Tensor SequenceEncoderImpl::forward(const torch::Tensor& x, const torch::Tensor& mask0) {
  torch::Tensor h = input_(x);  // [B, L0, D]
  torch::Tensor mask = mask0;
  if (pool_ > 1) {  // masked mean of `pool_` steps per token: [B, L0, D] -> [B, L, D]
    const int64_t B = h.size(0), L0 = h.size(1), D = h.size(2);
    const int64_t L1 = (L0 + pool_ - 1) / pool_;
    auto m = torch::zeros({B, L1 * pool_}, torch::kFloat32);
    m.narrow(1, 0, L0).copy_(mask0.to(torch::kFloat32));
    auto hp = torch::constant_pad_nd(h, {0, 0, 0, L1 * pool_ - L0});  // [B, L1·pool, D]
    auto mw = m.view({B, L1, pool_, 1});
    h = (hp.view({B, L1, pool_, D}) * mw).sum(2) / mw.sum(2).clamp_min(1.0);
    mask = mw.sum(2).squeeze(-1) > 0;  // [B, L]
  }
  const int64_t L = h.size(1);
  if (L > pe_.size(0))
    throw_invalid("evaluator: a sequence of " + std::to_string(L) + " steps is longer than the " +
                  std::to_string(pe_.size(0)) + " positions of the model");
  h = h + pe_.slice(0, 0, L).unsqueeze(0);  // [B, L, D]
  h = encoder_
          ->forward(h.transpose(0, 1), /*src_mask=*/torch::Tensor(),
                    /*src_key_padding_mask=*/mask.logical_not())
          .transpose(0, 1);                                // [B, L, D]
  auto m = mask.unsqueeze(-1).to(h.dtype());               // [B, L, 1]
  auto pooled = (h * m).sum(1) / m.sum(1).clamp_min(1.0);  // [B, D]
  return torch::nn::functional::normalize(output_(norm_(pooled)),
                                          torch::nn::functional::NormalizeFuncOptions().dim(1));
}

EvaluatorNetImpl::EvaluatorNetImpl(const EvaluatorConfig& c) : config_(c) {
  motion_ = register_module(
      "motion", SequenceEncoder(motion::smplrifke::kNumFeats, c, c.motion_layers, c.motion_pool));
  text_ = register_module("text", SequenceEncoder(c.word_dim, c, c.text_layers, 1));
}

torch::Tensor EvaluatorNetImpl::encode_motion(const torch::Tensor& x, const torch::Tensor& mask) {
  return motion_(x, mask);
}
torch::Tensor EvaluatorNetImpl::encode_text(const torch::Tensor& w, const torch::Tensor& mask) {
  return text_(w, mask);
}

}  // namespace stmc::evaluator
