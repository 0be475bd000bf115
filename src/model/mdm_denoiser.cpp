#include "model/mdm_denoiser.h"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>

#include "model/mdm_fast.h"
#include "stmc/error.h"

namespace stmc::model {

namespace {

constexpr double kLayerNormEps = 1e-5;    // nn.LayerNorm default (reference)
constexpr double kNormalizerEps = 1e-12;  // reference Normalizer eps (configs/mdm_smpl.yaml)

std::vector<int64_t> sizes_of(const torch::Tensor& t) {
  return std::vector<int64_t>(t.sizes().begin(), t.sizes().end());
}

torch::Tensor to_torch(const io::TensorData& td) {
  std::vector<float> v = td.to_f32();
  return torch::from_blob(v.data(), td.shape, torch::kFloat32).clone();
}

io::TensorData to_data(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  io::TensorData td;
  td.dtype = io::DType::kF32;
  td.shape = sizes_of(c);
  td.bytes.assign(reinterpret_cast<const char*>(c.data_ptr<float>()),
                  static_cast<size_t>(c.numel()) * sizeof(float));
  return td;
}

TensorShapes shapes_of(MdmDenoiserImpl& m) {
  TensorShapes out;
  for (const auto& p : m.named_parameters(/*recurse=*/true))
    out.emplace_back("denoiser." + p.key(), sizes_of(p.value()));
  const auto& c = m.config();
  out.push_back({"motion_normalizer.mean", {c.nfeats}});
  out.push_back({"motion_normalizer.std", {c.nfeats}});
  out.push_back({"text_normalizer.mean", {c.tx_dim}});
  out.push_back({"text_normalizer.std", {c.tx_dim}});
  return out;
}

void need(bool ok, const std::string& what) {
  if (!ok) throw_invalid("denoiser input: " + what);
}

std::atomic<bool> g_blas_attention{true};

std::atomic<bool>& fast_path_flag() {
  static std::atomic<bool> on{[] {
    const char* v = std::getenv("STMC_NO_FAST_PATH");
    return !(v != nullptr && std::strcmp(v, "1") == 0);
  }()};
  return on;
}

FloatSpan span_of(const torch::Tensor& t) {
  return {t.data_ptr<float>(), t.numel()};
}

// Attention of one group straight on the packed projections, without copies: for each element e
// (tokens offsets[e] .. +n) and head h, S = scale · Q Kᵀ, P = softmax(S), O = P V written into
// ctx at the head's columns. qkv [M, 3D] and ctx [M, D] are contiguous float rows, so Q, K, V and
// O of one head are strided matrices (leading dimension 3D, resp. D) that BLAS reads in place.
void blas_attention(SgemmFn gemm, const AttentionGroup& g, const torch::Tensor& qkv,
                    torch::Tensor& ctx, int64_t n_heads, double scale) {
  const int64_t d = ctx.size(1), dh = d / n_heads, n = g.n, gn = g.count;
  const float* base = qkv.data_ptr<float>();
  float* out = ctx.data_ptr<float>();
  const int in = static_cast<int>(n), idh = static_cast<int>(dh), ld3 = static_cast<int>(3 * d),
            ld1 = static_cast<int>(d);
  const float alpha = static_cast<float>(scale), one = 1.0f, zero = 0.0f;
  torch::Tensor s = torch::empty({gn * n_heads, n, n}, qkv.options());
  float* sp = s.data_ptr<float>();
  for (int64_t e = 0; e < gn; ++e) {
    for (int64_t h = 0; h < n_heads; ++h) {
      const float* q = base + g.offsets[e] * 3 * d + h * dh;
      // Row-major S (n×n) is column-major Sᵀ = K Qᵀ = Kcᵀ · Qc, with Kc = Kᵀ (dh×n, ld 3D).
      gemm("T", "N", &in, &in, &idh, &alpha, q + d, &ld3, q, &ld3, &zero,
           sp + (e * n_heads + h) * n * n, &in);
    }
  }
  const torch::Tensor p = torch::softmax(s, -1);
  const float* pp = p.data_ptr<float>();
  for (int64_t e = 0; e < gn; ++e) {
    for (int64_t h = 0; h < n_heads; ++h) {
      const float* v = base + g.offsets[e] * 3 * d + 2 * d + h * dh;
      // Oᵀ (dh×n, ld D) = Vc · Pᵀ with Vc = Vᵀ (dh×n, ld 3D), Pᵀ = row-major P read column-major.
      gemm("N", "N", &idh, &in, &in, &one, v, &ld3, pp + (e * n_heads + h) * n * n, &in, &zero,
           out + g.offsets[e] * d + h * dh, &ld1);
    }
  }
}

}  // namespace

bool blas_attention_available() {
  return blas_sgemm() != nullptr;
}

void set_blas_attention(bool on) {
  g_blas_attention = on;
}

bool fast_path_enabled() {
  return fast_path_flag().load() && blas_sgemm() != nullptr;
}

void set_fast_path(bool on) {
  fast_path_flag() = on;
}

namespace {
std::atomic<int>& fast_threads_setting() {
  static std::atomic<int> n{0};
  return n;
}
}  // namespace

int fast_path_threads() {
  return fast_threads_setting().load();
}

void set_fast_path_threads(int n) {
  fast_threads_setting() = n < 0 ? 0 : n;
}

std::shared_ptr<MdmFast> MdmDenoiserImpl::fast_weights() {
  // Null where a parameter is not a contiguous float32 CPU tensor (the torch path runs then).
  std::lock_guard<std::mutex> lock(fast_mu_);
  if (fast_params_.empty()) fast_params_ = parameters(/*recurse=*/true);
  std::vector<std::pair<const void*, int64_t>> sig;
  sig.reserve(fast_params_.size());
  for (const auto& p : fast_params_) {
    if (!p.is_cpu() || p.scalar_type() != torch::kFloat32 || !p.is_contiguous()) return nullptr;
    sig.emplace_back(p.data_ptr(), p._version());
  }
  if (fast_ && sig == fast_sig_) return fast_;
  const MdmConfig& c = config_;
  MdmFastDims dims;
  dims.d = c.latent_dim;
  dims.ff = c.ff_size;
  dims.heads = c.num_heads;
  dims.layers = c.num_layers;
  dims.nfeats = c.nfeats;
  dims.tx_dim = c.tx_dim;
  dims.tx_hidden = c.tx_hidden();
  dims.registers = c.nb_registers;
  dims.max_len = c.max_len;
  MdmFastSource w;
  w.registers = span_of(registers_);
  w.tx0_w = span_of(tx_lin0_->weight);
  w.tx0_b = span_of(tx_lin0_->bias);
  w.tx2_w = span_of(tx_lin2_->weight);
  w.tx2_b = span_of(tx_lin2_->bias);
  w.txn_w = span_of(tx_norm3_->weight);
  w.txn_b = span_of(tx_norm3_->bias);
  w.skel_w = span_of(skel_embedding_->weight);
  w.skel_b = span_of(skel_embedding_->bias);
  w.time0_w = span_of(time_lin0_->weight);
  w.time0_b = span_of(time_lin0_->bias);
  w.time2_w = span_of(time_lin2_->weight);
  w.time2_b = span_of(time_lin2_->bias);
  w.out_w = span_of(to_skel_layer_->weight);
  w.out_b = span_of(to_skel_layer_->bias);
  w.pe = span_of(pe_);
  for (const auto& l : layers_) {
    MdmFastLayerSource s;
    s.norm1_w = span_of(l->norm1->weight);
    s.norm1_b = span_of(l->norm1->bias);
    s.in_w = span_of(l->self_attn->in_proj_weight);
    s.in_b = span_of(l->self_attn->in_proj_bias);
    s.out_w = span_of(l->self_attn->out_proj->weight);
    s.out_b = span_of(l->self_attn->out_proj->bias);
    s.norm2_w = span_of(l->norm2->weight);
    s.norm2_b = span_of(l->norm2->bias);
    s.lin1_w = span_of(l->linear1->weight);
    s.lin1_b = span_of(l->linear1->bias);
    s.lin2_w = span_of(l->linear2->weight);
    s.lin2_b = span_of(l->linear2->bias);
    w.layers.push_back(s);
  }
  fast_ = std::make_shared<MdmFast>(dims, w);
  fast_sig_ = std::move(sig);
  return fast_;
}

torch::Tensor MdmDenoiserImpl::fast_forward(const torch::Tensor& x, const torch::Tensor& mask,
                                            const torch::Tensor& t, const torch::Tensor& tx,
                                            const torch::Tensor& tx_mask) {
  const std::shared_ptr<MdmFast> fast = fast_weights();
  if (!fast) return torch::Tensor();
  const torch::Tensor xc = x.contiguous(), mc = mask.contiguous(), tc = t.contiguous(),
                      txc = tx.contiguous(), tmc = tx_mask.contiguous();
  MdmFastInput in;
  in.b = x.size(0);
  in.l = x.size(1);
  in.k = tx.size(1);
  in.x = xc.data_ptr<float>();
  in.mask = mc.data_ptr<bool>();
  in.t = tc.data_ptr<int64_t>();
  in.tx = txc.data_ptr<float>();
  in.tx_mask = tmc.data_ptr<bool>();
  in.threads = fast_path_threads() > 0 ? fast_path_threads() : at::get_num_threads();
  torch::Tensor out = torch::empty({in.b, in.l, config_.nfeats}, x.options());
  fast->forward(in, out.data_ptr<float>());
  return out;
}

std::vector<AttentionGroup> attention_groups(const std::vector<int64_t>& lengths) {
  // Elements of equal token count share one batched attention call (e.g. the cond and uncond
  // copies of a crop, or the transition crops); a run of consecutive ones needs no gather.
  std::map<int64_t, std::vector<int64_t>> offsets_by_n;  // n -> packed offsets
  int64_t off = 0;
  for (const int64_t n : lengths) {
    if (n > 0) offsets_by_n[n].push_back(off);
    off += n;
  }
  std::vector<AttentionGroup> groups;
  for (const auto& [n, offs] : offsets_by_n) {
    AttentionGroup g;
    g.n = n;
    g.count = static_cast<int64_t>(offs.size());
    g.offset = offs[0];
    g.offsets = offs;
    bool consecutive = true;
    for (size_t i = 1; i < offs.size(); ++i) consecutive &= offs[i] == offs[i - 1] + n;
    if (!consecutive) {
      std::vector<int64_t> rows;
      for (const int64_t o : offs)
        for (int64_t r = 0; r < n; ++r) rows.push_back(o + r);
      g.rows = torch::tensor(rows, torch::kInt64);
    }
    groups.push_back(std::move(g));
  }
  return groups;
}

torch::Tensor sinusoidal_table(int max_len, int d) {
  // Same float32 ops, in the same order, as the reference PositionalEncoding.__init__.
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  const torch::Tensor position = torch::arange(0, max_len, f32).unsqueeze(1);  // [P, 1]
  const torch::Tensor div = torch::exp(torch::arange(0, d, 2, f32) * (-std::log(10000.0) / d));
  const torch::Tensor arg = position * div;  // [P, D/2]
  torch::Tensor pe = torch::zeros({max_len, d}, f32);
  using torch::indexing::Slice;
  pe.index_put_({Slice(), Slice(0, torch::indexing::None, 2)}, torch::sin(arg));
  pe.index_put_({Slice(), Slice(1, torch::indexing::None, 2)}, torch::cos(arg));
  return pe;
}

SelfAttentionImpl::SelfAttentionImpl(int d) {
  in_proj_weight = register_parameter("in_proj_weight", torch::empty({3 * d, d}));
  in_proj_bias = register_parameter("in_proj_bias", torch::zeros({3 * d}));
  out_proj = register_module("out_proj", torch::nn::Linear(d, d));
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_uniform_(in_proj_weight);  // as nn.MultiheadAttention
  out_proj->bias.zero_();
}

EncoderLayerImpl::EncoderLayerImpl(int d, int ff) {
  self_attn = register_module("self_attn", SelfAttention(d));
  linear1 = register_module("linear1", torch::nn::Linear(d, ff));
  linear2 = register_module("linear2", torch::nn::Linear(ff, d));
  norm1 = register_module(
      "norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d}).eps(kLayerNormEps)));
  norm2 = register_module(
      "norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d}).eps(kLayerNormEps)));
}

MdmDenoiserImpl::MdmDenoiserImpl(const MdmConfig& config) : config_(config) {
  config_.validate("denoiser");
  const int d = config_.latent_dim;
  // Registration order = the reference's state_dict() order.
  registers_ = register_parameter("registers", torch::randn({config_.nb_registers, d}));
  tx_lin0_ = torch::nn::Linear(config_.tx_dim, config_.tx_hidden());
  tx_lin2_ = torch::nn::Linear(config_.tx_hidden(), d);
  tx_norm3_ = torch::nn::LayerNorm(torch::nn::LayerNormOptions({d}).eps(kLayerNormEps));
  tx_embedding_ = register_module(
      "tx_embedding", torch::nn::Sequential(tx_lin0_, torch::nn::GELU(), tx_lin2_, tx_norm3_));
  skel_embedding_ = register_module("skel_embedding", torch::nn::Linear(config_.nfeats, d));
  auto timestep_encoder =
      register_module("timestep_encoder", std::make_shared<torch::nn::Module>());
  time_lin0_ = torch::nn::Linear(d, d);
  time_lin2_ = torch::nn::Linear(d, d);
  timestep_encoder->register_module(
      "time_embed", torch::nn::Sequential(time_lin0_, torch::nn::SiLU(), time_lin2_));
  auto encoder = register_module("seqTransEncoder", std::make_shared<torch::nn::Module>());
  auto list = encoder->register_module("layers", torch::nn::ModuleList());
  for (int i = 0; i < config_.num_layers; ++i) {
    layers_.emplace_back(d, config_.ff_size);
    list->push_back(layers_.back());
  }
  to_skel_layer_ = register_module("to_skel_layer", torch::nn::Linear(d, config_.nfeats));
  pe_ = sinusoidal_table(config_.max_len, d);
  eval();
  for (auto& p : parameters()) p.set_requires_grad(false);
}

void MdmDenoiserImpl::set_bf16(bool on) {
  bf16_layers_.clear();
  if (!on) return;
  torch::NoGradGuard no_grad;
  const auto bf16_t = [](const torch::Tensor& w) { return w.to(torch::kBFloat16).t(); };
  for (const auto& layer : layers_) {
    Bf16Weights w;
    w.in_proj_t = bf16_t(layer->self_attn->in_proj_weight);
    w.out_proj_t = bf16_t(layer->self_attn->out_proj->weight);
    w.linear1_t = bf16_t(layer->linear1->weight);
    w.linear2_t = bf16_t(layer->linear2->weight);
    w.linear1_bias = layer->linear1->bias.to(torch::kBFloat16);
    bf16_layers_.push_back(std::move(w));
  }
}

torch::Tensor MdmDenoiserImpl::encoder_layer(const EncoderLayer& layer, const Bf16Weights* bf16,
                                             const torch::Tensor& h,
                                             const std::vector<AttentionGroup>& groups) const {
  const int64_t d = config_.latent_dim, n_heads = config_.num_heads, dh = d / n_heads;
  const int64_t m = h.size(0);
  const auto& sa = layer->self_attn;
  // Self-attention block on LN1(h), all tokens at once: [M, 3D] = [q | k | v].
  const torch::Tensor a =
      torch::layer_norm(h, {d}, layer->norm1->weight, layer->norm1->bias, kLayerNormEps);
  // bf16: the product in bfloat16 (float32 accumulation, rounded to bf16), widened to float32
  // before the bias. Every mixed op converts explicitly: libtorch 1.13's mixed bf16/f32
  // elementwise ops are not vectorized (add(bf16, f32) on [1400, 2048]: 162 ms against 0.4 ms).
  const auto bf16_mm = [](const torch::Tensor& x, const torch::Tensor& w_t) {
    return torch::mm(x.to(torch::kBFloat16), w_t).to(torch::kFloat32);
  };
  const torch::Tensor qkv = bf16 ? bf16_mm(a, bf16->in_proj_t).add_(sa->in_proj_bias)
                                 : torch::addmm(sa->in_proj_bias, a, sa->in_proj_weight.t());
  torch::Tensor ctx = torch::empty({m, d}, h.options());  // [M, D] heads concatenated
  const double scale = 1.0 / std::sqrt(static_cast<double>(dh));
  const SgemmFn gemm = blas_sgemm();
  const bool in_place = gemm != nullptr && g_blas_attention.load() && qkv.is_cpu() &&
                        qkv.scalar_type() == torch::kFloat32 && qkv.is_contiguous() &&
                        m * 3 * d < (int64_t{1} << 31);
  for (const auto& g : groups) {
    if (in_place) {
      blas_attention(gemm, g, qkv, ctx, n_heads, scale);
      continue;
    }
    // g.count elements of g.n tokens each, only their own tokens: no padding, so no mask.
    const int64_t gn = g.count, n = g.n;
    const torch::Tensor blk =
        (g.rows.defined() ? qkv.index_select(0, g.rows) : qkv.narrow(0, g.offset, gn * n))
            .view({gn, n, 3, n_heads, dh});
    auto heads = [&](int64_t which) {  // [G·H, n, dh]
      return blk.select(2, which).permute({0, 2, 1, 3}).reshape({gn * n_heads, n, dh});
    };
    const torch::Tensor q = heads(0), k = heads(1), v = heads(2);
    torch::Tensor s = torch::empty({gn * n_heads, n, n}, h.options());
    s = torch::baddbmm(s, q, k.transpose(1, 2), /*beta=*/0.0, /*alpha=*/scale);  // [G·H, n, n]
    s = torch::softmax(s, -1);
    const torch::Tensor o =
        torch::bmm(s, v).view({gn, n_heads, n, dh}).permute({0, 2, 1, 3}).reshape({gn * n, d});
    if (g.rows.defined())
      ctx.index_copy_(0, g.rows, o);
    else
      ctx.narrow(0, g.offset, gn * n).copy_(o);
  }
  if (bf16) {
    // The residual stream stays float32. The feed-forward's hidden [M, ff] stays bf16 from
    // linear1's product through its bias and GELU into linear2 (two fewer passes over the
    // largest activation; x0 relative error 3.3e-3 against 3.1e-3 with it widened, full size).
    torch::Tensor out = bf16_mm(ctx, bf16->out_proj_t).add_(h);
    out.add_(sa->out_proj->bias);
    const torch::Tensor b =
        torch::layer_norm(out, {d}, layer->norm2->weight, layer->norm2->bias, kLayerNormEps);
    const torch::Tensor f =
        torch::gelu(torch::mm(b.to(torch::kBFloat16), bf16->linear1_t).add_(bf16->linear1_bias));
    out.add_(torch::mm(f, bf16->linear2_t).to(torch::kFloat32));
    out.add_(layer->linear2->bias);
    return out;
  }
  torch::Tensor out = torch::addmm(h, ctx, sa->out_proj->weight.t());  // h + SA(LN1 h)
  out.add_(sa->out_proj->bias);
  // Feed-forward block: out += linear2(gelu(linear1(LN2 out))).
  const torch::Tensor b =
      torch::layer_norm(out, {d}, layer->norm2->weight, layer->norm2->bias, kLayerNormEps);
  const torch::Tensor f =
      torch::gelu(torch::addmm(layer->linear1->bias, b, layer->linear1->weight.t()));
  out.addmm_(f, layer->linear2->weight.t());
  out.add_(layer->linear2->bias);
  return out;
}

torch::Tensor MdmDenoiserImpl::forward(const torch::Tensor& x, const torch::Tensor& mask,
                                       const torch::Tensor& t, const torch::Tensor& tx,
                                       const torch::Tensor& tx_mask, MdmActivations* debug) {
  torch::NoGradGuard no_grad;
  const MdmConfig& c = config_;
  need(x.dim() == 3 && x.size(2) == c.nfeats && x.scalar_type() == torch::kFloat32,
       "x must be float32 [B, L, " + std::to_string(c.nfeats) + "]");
  const int64_t n_b = x.size(0), n_l = x.size(1);
  need(mask.dim() == 2 && mask.size(0) == n_b && mask.size(1) == n_l &&
           mask.scalar_type() == torch::kBool,
       "mask must be bool [B, L]");
  need(t.dim() == 1 && t.size(0) == n_b && t.scalar_type() == torch::kInt64, "t must be int64 [B]");
  need(tx.dim() == 3 && tx.size(0) == n_b && tx.size(2) == c.tx_dim &&
           tx.scalar_type() == torch::kFloat32,
       "tx must be float32 [B, K, " + std::to_string(c.tx_dim) + "]");
  const int64_t n_k = tx.size(1), n_r = c.nb_registers, d = c.latent_dim;
  need(tx_mask.dim() == 2 && tx_mask.size(0) == n_b && tx_mask.size(1) == n_k &&
           tx_mask.scalar_type() == torch::kBool,
       "tx_mask must be bool [B, K]");
  const int64_t n_info = 1 + n_k + n_r, n_tok = n_info + n_l;
  need(n_tok <= c.max_len, "sequence of " + std::to_string(n_tok) +
                               " tokens exceeds the positional table (" +
                               std::to_string(c.max_len) + ")");
  if (debug == nullptr && bf16_layers_.empty() && x.is_cpu() && mask.is_cpu() && t.is_cpu() &&
      tx.is_cpu() && tx_mask.is_cpu() && fast_path_enabled()) {
    torch::Tensor y = fast_forward(x, mask, t, tx, tx_mask);
    if (y.defined()) return y;
  }
  if (n_b > 0) {
    const int64_t t_min = t.min().item<int64_t>(), t_max = t.max().item<int64_t>();
    need(t_min >= 0 && t_max < c.max_len, "diffusion step t out of range");
  }

  // Token embeddings in the padded layout ([B, N, D]), as the reference builds xseq.
  const torch::Tensor time_emb = time_lin2_(torch::silu(time_lin0_(pe_.index_select(0, t))));
  const torch::Tensor tx_emb = tx_norm3_(tx_lin2_(torch::gelu(tx_lin0_(tx))));  // [B, K, D]
  const torch::Tensor skel_emb = skel_embedding_(x);                            // [B, L, D]
  torch::Tensor xseq = torch::cat(
      {time_emb.unsqueeze(1), tx_emb, registers_.unsqueeze(0).expand({n_b, n_r, d}), skel_emb}, 1);
  xseq.add_(pe_.narrow(0, 0, n_tok).unsqueeze(0));  // PE on all tokens, positions 0..N-1

  // Pack the valid tokens (aug_mask) of all elements: [M, D], elements in order.
  const auto bool_opts = torch::TensorOptions().dtype(torch::kBool);
  const torch::Tensor aug_mask = torch::cat(
      {torch::ones({n_b, 1}, bool_opts), tx_mask, torch::ones({n_b, n_r}, bool_opts), mask}, 1);
  const torch::Tensor flat_valid = aug_mask.reshape({-1});         // [B*N]
  const torch::Tensor idx = flat_valid.nonzero().squeeze(1);       // [M]
  const torch::Tensor counts = aug_mask.sum(1).to(torch::kInt64);  // [B]
  const std::vector<AttentionGroup> groups = attention_groups(
      std::vector<int64_t>(counts.data_ptr<int64_t>(), counts.data_ptr<int64_t>() + n_b));
  torch::Tensor h = xseq.reshape({n_b * n_tok, d}).index_select(0, idx);  // [M, D]

  auto unpack = [&](const torch::Tensor& packed) {
    return torch::zeros({n_b * n_tok, d}, packed.options())
        .index_copy_(0, idx, packed)
        .view({n_b, n_tok, d});
  };
  if (debug) {
    debug->time_emb = time_emb;
    debug->tx_emb = tx_emb;
    debug->skel_emb = skel_emb;
    debug->xseq = xseq;
    debug->layers.clear();
  }
  for (size_t i = 0; i < layers_.size(); ++i) {
    h = encoder_layer(layers_[i], bf16_layers_.empty() ? nullptr : &bf16_layers_[i], h, groups);
    if (debug) debug->layers.push_back(unpack(h));
  }

  // Output projection on the valid frames only; padded frames stay zero.
  const torch::Tensor frames = mask.reshape({-1}).nonzero().squeeze(1);  // into [B*L]
  const torch::Tensor padded_pos =
      frames.div(n_l, "floor") * n_tok + n_info + frames.remainder(n_l);  // into [B*N]
  const torch::Tensor packed_pos = flat_valid.to(torch::kInt64).cumsum(0) - 1;
  const torch::Tensor rows = packed_pos.index_select(0, padded_pos);  // into [M]
  const torch::Tensor y = to_skel_layer_(h.index_select(0, rows));    // [Mf, F]
  return torch::zeros({n_b * n_l, c.nfeats}, y.options())
      .index_copy_(0, frames, y)
      .view({n_b, n_l, c.nfeats});
}

TensorShapes mdm_state_dict_shapes(const MdmConfig& config) {
  // Building the module (random init) costs ~1 s at full size: remember the recent answers.
  static std::mutex mu;
  static std::map<std::string, TensorShapes> cache;
  const std::string key = config.to_json().dump();
  {
    std::lock_guard<std::mutex> lock(mu);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
  }
  MdmDenoiser m(config);
  TensorShapes shapes = shapes_of(*m);
  std::lock_guard<std::mutex> lock(mu);
  if (cache.size() > 16) cache.clear();
  cache.emplace(key, shapes);
  return shapes;
}

// ----------------------------------------------------------------------------------------------

MdmModel::MdmModel(const MdmConfig& config) : module_(config) {
  motion_mean_ = torch::zeros({config.nfeats});
  motion_std_ = torch::ones({config.nfeats});
  text_mean_ = torch::zeros({config.tx_dim});
  text_std_ = torch::ones({config.tx_dim});
}

std::unique_ptr<MdmModel> MdmModel::random(const MdmConfig& config, uint64_t seed) {
  torch::manual_seed(seed);
  return std::unique_ptr<MdmModel>(new MdmModel(config));
}

std::unique_ptr<MdmModel> MdmModel::from_state_dict(const MdmConfig& config,
                                                    const io::SafeTensors& tensors,
                                                    const std::string& label,
                                                    const std::vector<std::string>& ignored) {
  std::unique_ptr<MdmModel> m(new MdmModel(config));
  check_state_dict(shapes_of(*m->module_), tensors, label, ignored);
  torch::NoGradGuard no_grad;
  for (auto& p : m->module_->named_parameters(true))
    p.value().copy_(to_torch(tensors.get("denoiser." + p.key())));
  m->motion_mean_ = to_torch(tensors.get("motion_normalizer.mean"));
  m->motion_std_ = to_torch(tensors.get("motion_normalizer.std"));
  m->text_mean_ = to_torch(tensors.get("text_normalizer.mean"));
  m->text_std_ = to_torch(tensors.get("text_normalizer.std"));
  return m;
}

io::SafeTensors MdmModel::state_dict() const {
  io::SafeTensors st;
  for (const auto& p : module_->named_parameters(true))
    st.add("denoiser." + p.key(), to_data(p.value()));
  st.add("motion_normalizer.mean", to_data(motion_mean_));
  st.add("motion_normalizer.std", to_data(motion_std_));
  st.add("text_normalizer.mean", to_data(text_mean_));
  st.add("text_normalizer.std", to_data(text_std_));
  return st;
}

int64_t MdmModel::n_parameters() const {
  int64_t n = 0;
  for (const auto& p : module_->parameters()) n += p.numel();
  return n;
}

std::unique_ptr<MdmModel> MdmModel::from_model_file(const ModelFile& file,
                                                    const std::string& label) {
  return from_state_dict(file.architecture, file.tensors, label,
                         {kTextTablePrefix, kTextVocabPrefix, kClipPrefix});
}

ModelFile MdmModel::to_model_file() const {
  ModelFile f;
  f.architecture = config();
  f.features.nfeats = config().nfeats;
  f.text_encoder.dim = config().tx_dim;
  f.tensors = state_dict();
  return f;
}

torch::Tensor MdmModel::forward(const sampler::DenoiserInput& in) {
  return module_->forward(in.x, in.mask, in.t, in.tx, in.tx_mask);
}

torch::Tensor MdmModel::forward_differentiable(const sampler::DenoiserInput& in) {
  if (module_->is_training())
    throw_internal("MdmModel::forward_differentiable: the module is in training mode");
  return module_->forward_train(in.x, in.mask, in.t, in.tx, in.tx_mask);
}

torch::Tensor MdmModel::forward_debug(const sampler::DenoiserInput& in, MdmActivations* debug) {
  return module_->forward(in.x, in.mask, in.t, in.tx, in.tx_mask, debug);
}

torch::Tensor MdmModel::normalize_text(const torch::Tensor& raw, const torch::Tensor& mask) const {
  return normalize_text(raw) * mask.unsqueeze(-1).to(raw.scalar_type());
}

torch::Tensor MdmModel::normalize_text(const torch::Tensor& raw) const {
  return (raw - text_mean_) / (text_std_ + kNormalizerEps);
}

torch::Tensor MdmModel::normalize_motion(const torch::Tensor& x) const {
  return (x - motion_mean_) / (motion_std_ + kNormalizerEps);
}

torch::Tensor MdmModel::unnormalize_motion(const torch::Tensor& x) const {
  return x * (motion_std_ + kNormalizerEps) + motion_mean_;
}

}  // namespace stmc::model
