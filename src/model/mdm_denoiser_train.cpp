// The training forward of the MDM-SMPL denoiser (spec §5): padded layout [B, N, D] with a key
// padding mask, as nn.TransformerEncoder(norm_first=True) runs it, so autograd and dropout work.
#include <cmath>
#include <limits>

#include "model/mdm_denoiser.h"

namespace stmc::model {

namespace {
constexpr double kLayerNormEps = 1e-5;  // nn.LayerNorm default (reference)
}

torch::Tensor MdmDenoiserImpl::forward_train(const torch::Tensor& x, const torch::Tensor& mask,
                                             const torch::Tensor& t, const torch::Tensor& tx,
                                             const torch::Tensor& tx_mask) {
  const MdmConfig& c = config_;
  const bool train = is_training();
  const double p = c.dropout;
  const int64_t n_b = x.size(0), n_l = x.size(1), n_k = tx.size(1), n_r = c.nb_registers;
  const int64_t d = c.latent_dim, n_heads = c.num_heads, dh = d / n_heads;
  const int64_t n_info = 1 + n_k + n_r, n_tok = n_info + n_l;
  TORCH_CHECK(n_tok <= c.max_len, "sequence exceeds the positional table");

  const torch::Tensor time_emb = time_lin2_(torch::silu(time_lin0_(pe_.index_select(0, t))));
  const torch::Tensor tx_emb = tx_norm3_(tx_lin2_(torch::gelu(tx_lin0_(tx))));  // [B, K, D]
  const torch::Tensor skel_emb = skel_embedding_(x);                            // [B, L, D]
  torch::Tensor h = torch::cat(
      {time_emb.unsqueeze(1), tx_emb, registers_.unsqueeze(0).expand({n_b, n_r, d}), skel_emb}, 1);
  h = torch::dropout(h + pe_.narrow(0, 0, n_tok).unsqueeze(0), p, train);  // PE + its dropout

  // Key padding: -inf on padded keys ([B, 1, 1, N]); the time token and the registers are always
  // valid, so no softmax row is empty (an all-masked text is allowed).
  const auto bool_opts = torch::TensorOptions().dtype(torch::kBool);
  const torch::Tensor aug_mask = torch::cat(
      {torch::ones({n_b, 1}, bool_opts), tx_mask, torch::ones({n_b, n_r}, bool_opts), mask}, 1);
  const torch::Tensor key_bias = torch::zeros({n_b, 1, 1, n_tok}, h.options())
                                     .masked_fill(aug_mask.logical_not().view({n_b, 1, 1, n_tok}),
                                                  -std::numeric_limits<float>::infinity());
  const double scale = 1.0 / std::sqrt(static_cast<double>(dh));
  for (const auto& layer : layers_) {
    const auto& sa = layer->self_attn;
    const torch::Tensor a =
        torch::layer_norm(h, {d}, layer->norm1->weight, layer->norm1->bias, kLayerNormEps);
    const torch::Tensor qkv = torch::linear(a, sa->in_proj_weight, sa->in_proj_bias)
                                  .view({n_b, n_tok, 3, n_heads, dh})
                                  .permute({2, 0, 3, 1, 4});  // [3, B, H, N, dh]
    torch::Tensor s = torch::matmul(qkv[0] * scale, qkv[1].transpose(-2, -1)) + key_bias;
    s = torch::dropout(torch::softmax(s, -1), p, train);
    const torch::Tensor ctx =
        torch::matmul(s, qkv[2]).transpose(1, 2).reshape({n_b, n_tok, d});  // [B, N, D]
    h = h + torch::dropout(torch::linear(ctx, sa->out_proj->weight, sa->out_proj->bias), p, train);
    const torch::Tensor b =
        torch::layer_norm(h, {d}, layer->norm2->weight, layer->norm2->bias, kLayerNormEps);
    const torch::Tensor f = torch::dropout(
        torch::gelu(torch::linear(b, layer->linear1->weight, layer->linear1->bias)), p, train);
    h = h +
        torch::dropout(torch::linear(f, layer->linear2->weight, layer->linear2->bias), p, train);
  }
  const torch::Tensor y = to_skel_layer_(h.narrow(1, n_info, n_l));  // [B, L, F]
  return y * mask.unsqueeze(-1).to(y.scalar_type());
}

}  // namespace stmc::model
