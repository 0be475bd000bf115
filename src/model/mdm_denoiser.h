// The MDM-SMPL denoiser in libtorch (spec §5, reference `src/model/mdm_smpl.py`
// TransformerDenoiser inside GaussianDiffusion). Module and parameter names equal the reference
// state-dict names without the "denoiser." prefix, so checkpoints load by name.
//
// Token sequence per element (padded layout, N = 1 + K + R + L):
//   [time token, K text tokens, R registers, L motion frames] + sinusoidal PE at positions 0..N-1,
// then num_layers pre-norm encoder layers (x += SA(LN1 x); x += FF(LN2 x); exact GELU; no final
// norm) with padded tokens masked as attention keys, then Linear(D -> nfeats) on the frames.
//
// Inference packs the valid tokens of all elements into one [M, D] matrix, so the per-token
// layers (QKV, out-projection, feed-forward: ~94% of the FLOPs) never touch padding; attention
// runs per element on its own tokens, which equals the reference's key-padding-masked softmax.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "io/safetensors.h"
#include "model/mdm_config.h"
#include "model/model_file.h"
#include "sampler/denoiser.h"

namespace stmc::model {

// Intermediate activations in the reference's padded layout (golden `debug.*` tensors); values at
// padded positions are zero here (they are meaningless in the reference).
struct MdmActivations {
  torch::Tensor time_emb;             // [B, D]
  torch::Tensor tx_emb;               // [B, K, D]
  torch::Tensor skel_emb;             // [B, L, D]
  torch::Tensor xseq;                 // [B, N, D] after the PE
  std::vector<torch::Tensor> layers;  // num_layers x [B, N, D]
};

// nn.MultiheadAttention's parameters: in_proj_weight [3D, D] = [Wq; Wk; Wv], in_proj_bias [3D],
// out_proj (Linear D -> D). The computation lives in MdmDenoiserImpl (packed layout).
struct SelfAttentionImpl : torch::nn::Module {
  explicit SelfAttentionImpl(int d);
  torch::Tensor in_proj_weight, in_proj_bias;
  torch::nn::Linear out_proj{nullptr};
};
TORCH_MODULE(SelfAttention);

// nn.TransformerEncoderLayer(norm_first=True) parameters.
struct EncoderLayerImpl : torch::nn::Module {
  EncoderLayerImpl(int d, int ff);
  SelfAttention self_attn{nullptr};
  torch::nn::Linear linear1{nullptr}, linear2{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
};
TORCH_MODULE(EncoderLayer);

// Sequences of equal token count batched together in attention (packed layout).
struct AttentionGroup {
  int64_t n = 0;       // tokens per element
  int64_t count = 0;   // elements in the group
  int64_t offset = 0;  // packed row of the first element (when consecutive)
  torch::Tensor rows;  // [count·n] packed rows, undefined when the elements are consecutive
  std::vector<int64_t> offsets;  // packed row of each element's first token
};
std::vector<AttentionGroup> attention_groups(const std::vector<int64_t>& lengths);

// Inference attention runs straight on the packed q/k/v rows with the process's BLAS sgemm (no
// head copies, one call per element and head) where libtorch's BLAS exports it (OpenBLAS here);
// otherwise, or when switched off (tests, benchmarks), with torch's baddbmm/bmm per group.
bool blas_attention_available();
void set_blas_attention(bool on);

// The dispatch-free float32 inference forward (mdm_fast.h): MdmDenoiserImpl::forward takes it
// for float32 CPU weights without bf16 and without debug activations, where BLAS sgemm is found.
// On by default; STMC_NO_FAST_PATH=1 in the environment (read once) or set_fast_path(false)
// switches it off, and forward() is then the torch path (tests and benchmarks compare the two).
bool fast_path_enabled();
void set_fast_path(bool on);
// Threads of the fast forward (MdmFastInput::threads, core::ForkJoinPool); 0 (the default):
// libtorch's intra-op count. The engine sets it and keeps libtorch at one thread, so the
// sampler's small elementwise ops do not wake OpenMP's spinning team (measured: with libtorch
// at 2 threads the shipped model's step was slower than at 1, although its forward was 1.5x
// faster; docs/performance.md).
int fast_path_threads();
void set_fast_path_threads(int n);

class MdmFast;

class MdmDenoiserImpl : public torch::nn::Module {
 public:
  explicit MdmDenoiserImpl(const MdmConfig& config);

  // x [B, L, nfeats] f32 (normalized), mask [B, L] bool, t [B] int64 in [0, max_len),
  // tx [B, K, tx_dim] f32 (normalized, K <= max tokens), tx_mask [B, K] bool.
  // Returns the x0 prediction [B, L, nfeats]; padded frames are zero.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask, const torch::Tensor& t,
                        const torch::Tensor& tx, const torch::Tensor& tx_mask,
                        MdmActivations* debug = nullptr);

  // The same network in the padded layout, differentiable, with the reference's dropout when
  // the module is in training mode (PE dropout, attention-weight dropout, dropout after SA, in
  // and after FF: nn.TransformerEncoderLayer). Padded keys are masked; padded frames are zero.
  // Arguments as forward(). Implemented in mdm_denoiser_train.cpp; forward() stays the
  // inference path (eval mode it equals this one to float rounding).
  torch::Tensor forward_train(const torch::Tensor& x, const torch::Tensor& mask,
                              const torch::Tensor& t, const torch::Tensor& tx,
                              const torch::Tensor& tx_mask);

  // bf16 GEMMs (stmc::Precision::kBf16): the transformer layers' QKV, out-projection and
  // feed-forward products take bfloat16 activations and weights and accumulate in float32
  // (libtorch's bf16 matmul, which is oneDNN's on CPUs with AVX512-BF16; its product is rounded
  // to bf16); the feed-forward's hidden layer stays bf16 (its bias and GELU in bf16), the other
  // products are widened to float32: the residual stream, the other biases, the layer norms,
  // attention, the embeddings and the output layer are float32. Switching on
  // makes bfloat16 copies of those weights (after changing the weights, switch off and on again);
  // switching off drops them, and forward() is then the float32 path, bit for bit.
  void set_bf16(bool on);
  bool bf16() const { return !bf16_layers_.empty(); }

  const MdmConfig& config() const { return config_; }
  // The float32 sinusoidal table [max_len, D] (not a parameter: the reference does not save it).
  const torch::Tensor& pe() const { return pe_; }

 private:
  // A layer's bfloat16 weights as transposed views ([in, out]) for mm, and linear1's bias.
  struct Bf16Weights {
    torch::Tensor in_proj_t, out_proj_t, linear1_t, linear2_t, linear1_bias;
  };
  // forward() on the fast path; the weights are repacked when a parameter changed (its version
  // counter or storage) since the last call.
  torch::Tensor fast_forward(const torch::Tensor& x, const torch::Tensor& mask,
                             const torch::Tensor& t, const torch::Tensor& tx,
                             const torch::Tensor& tx_mask);
  std::shared_ptr<MdmFast> fast_weights();

  torch::Tensor encoder_layer(const EncoderLayer& layer, const Bf16Weights* bf16,
                              const torch::Tensor& h,
                              const std::vector<AttentionGroup>& groups) const;

  MdmConfig config_;
  torch::Tensor registers_;  // [R, D]
  torch::nn::Sequential tx_embedding_{nullptr};
  torch::nn::Linear tx_lin0_{nullptr}, tx_lin2_{nullptr};
  torch::nn::LayerNorm tx_norm3_{nullptr};
  torch::nn::Linear skel_embedding_{nullptr};
  torch::nn::Linear time_lin0_{nullptr}, time_lin2_{nullptr};
  std::vector<EncoderLayer> layers_;
  std::vector<Bf16Weights> bf16_layers_;  // one per layer while bf16 is on, else empty
  torch::nn::Linear to_skel_layer_{nullptr};
  torch::Tensor pe_;
  std::mutex fast_mu_;
  std::shared_ptr<MdmFast> fast_;
  std::vector<torch::Tensor> fast_params_;                 // parameters(), taken on first use
  std::vector<std::pair<const void*, int64_t>> fast_sig_;  // data pointer, version per parameter
};
TORCH_MODULE(MdmDenoiser);

// The sinusoidal positional-encoding table computed in float32 exactly like the reference
// PositionalEncoding: div = exp(arange(0, D, 2)·(−ln 10000 / D)), arg = pos·div, sin/cos.
torch::Tensor sinusoidal_table(int max_len, int d);  // [max_len, d] f32

// The model as the sampler sees it, plus its normalizers (reference Normalizer, eps 1e-12).
class MdmModel : public sampler::Denoiser {
 public:
  // Random weights (libtorch default init) from `seed`; normalizers mean 0, std 1.
  static std::unique_ptr<MdmModel> random(const MdmConfig& config, uint64_t seed);
  // Strict load of reference state-dict names (denoiser.*, *_normalizer.{mean,std}); any other
  // tensor whose name starts with one of `ignored_prefixes` is skipped, all else is checked.
  static std::unique_ptr<MdmModel> from_state_dict(const MdmConfig& config,
                                                   const io::SafeTensors& tensors,
                                                   const std::string& label,
                                                   const std::vector<std::string>& ignored = {});

  // From a validated model file (text_table.* tensors are not the model's).
  static std::unique_ptr<MdmModel> from_model_file(const ModelFile& file, const std::string& label);
  // A model file with this model's architecture and weights and default metadata (features,
  // diffusion, text encoder) for the caller to complete.
  ModelFile to_model_file() const;

  torch::Tensor forward(const sampler::DenoiserInput& in) override;
  // forward_train in eval mode (no dropout): differentiable in in.x, the weights frozen.
  torch::Tensor forward_differentiable(const sampler::DenoiserInput& in) override;
  int n_features() const override { return module_->config().nfeats; }
  // The forward pass that also records the intermediate activations.
  torch::Tensor forward_debug(const sampler::DenoiserInput& in, MdmActivations* debug);

  // (raw − mean) / (std + 1e-12), zeroed where mask is false. raw [B, K, tx_dim], mask [B, K].
  torch::Tensor normalize_text(const torch::Tensor& raw, const torch::Tensor& mask) const;
  torch::Tensor normalize_text(const torch::Tensor& raw) const;    // no padding
  torch::Tensor normalize_motion(const torch::Tensor& x) const;    // [..., nfeats]
  torch::Tensor unnormalize_motion(const torch::Tensor& x) const;  // x·(std + 1e-12) + mean

  // All tensors under the reference names, in state_dict() order (float32).
  io::SafeTensors state_dict() const;
  const MdmConfig& config() const { return module_->config(); }
  MdmDenoiser& module() { return module_; }
  int64_t n_parameters() const;
  // MdmDenoiserImpl::set_bf16 (the engine's GenerateOptions::precision).
  void set_bf16(bool on) { module_->set_bf16(on); }
  bool bf16() const { return module_->bf16(); }

 private:
  explicit MdmModel(const MdmConfig& config);
  MdmDenoiser module_;
  torch::Tensor motion_mean_, motion_std_, text_mean_, text_std_;
};

}  // namespace stmc::model
