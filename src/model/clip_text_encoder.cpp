#include "model/clip_text_encoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

#include "stmc/error.h"

namespace stmc::model {

namespace {

constexpr double kLayerNormEps = 1e-5;

// F16 / F32 straight from the bytes (torch's vectorised widening: the 63 M values of ViT-B/32
// load several times faster than through TensorData::to_f32); other dtypes through it.
torch::Tensor to_f32(const io::TensorData& t) {
  void* data = const_cast<char*>(t.bytes.data());
  if (t.dtype == io::DType::kF16)
    return torch::from_blob(data, t.shape, torch::kFloat16).to(torch::kFloat32);
  if (t.dtype == io::DType::kF32) return torch::from_blob(data, t.shape, torch::kFloat32).clone();
  std::vector<float> v = t.to_f32();
  return torch::from_blob(v.data(), t.shape, torch::kFloat32).clone();
}

}  // namespace

ClipTextTower::ClipTextTower(const ClipTextConfig& config, const io::SafeTensors& st,
                             const std::string& prefix)
    : config_(config) {
  config_.validate("CLIP text tower");
  auto get = [&](const std::string& n) { return to_f32(st.get(prefix + n)); };
  token_embedding_ = get("token_embedding.weight");
  positional_embedding_ = get("positional_embedding");
  ln_final_w_ = get("ln_final.weight");
  ln_final_b_ = get("ln_final.bias");
  text_projection_ = get("text_projection");
  for (int i = 0; i < config_.layers; ++i) {
    const std::string p = "transformer.resblocks." + std::to_string(i) + ".";
    blocks_.push_back({get(p + "ln_1.weight"), get(p + "ln_1.bias"), get(p + "attn.in_proj_weight"),
                       get(p + "attn.in_proj_bias"), get(p + "attn.out_proj.weight"),
                       get(p + "attn.out_proj.bias"), get(p + "ln_2.weight"), get(p + "ln_2.bias"),
                       get(p + "mlp.c_fc.weight"), get(p + "mlp.c_fc.bias"),
                       get(p + "mlp.c_proj.weight"), get(p + "mlp.c_proj.bias")});
  }
}

ClipTextTower ClipTextTower::random(const ClipTextConfig& c, uint64_t seed) {
  c.validate("CLIP text tower");
  torch::NoGradGuard no_grad;
  auto gen = at::detail::createCPUGenerator(seed);
  auto randn = [&](std::vector<int64_t> shape, double std) {
    return at::normal(0.0, std, shape, gen).to(torch::kFloat32);
  };
  const double W = c.width, L = c.layers;
  ClipTextTower t;
  t.config_ = c;
  // CLIP.initialize_parameters' scales; LayerNorms and biases perturbed so none is trivial.
  t.token_embedding_ = randn({c.vocab_size, c.width}, 0.02);
  t.positional_embedding_ = randn({c.context_length, c.width}, 0.01);
  t.ln_final_w_ = 1 + randn({c.width}, 0.1);
  t.ln_final_b_ = randn({c.width}, 0.1);
  t.text_projection_ = randn({c.width, c.embed_dim}, std::pow(W, -0.5));
  const double proj_std = std::pow(W, -0.5) * std::pow(2 * L, -0.5);
  for (int i = 0; i < c.layers; ++i) {
    t.blocks_.push_back({1 + randn({c.width}, 0.1), randn({c.width}, 0.1),
                         randn({3 * c.width, c.width}, std::pow(W, -0.5)),
                         randn({3 * c.width}, 0.1), randn({c.width, c.width}, proj_std),
                         randn({c.width}, 0.1), 1 + randn({c.width}, 0.1), randn({c.width}, 0.1),
                         randn({c.mlp_width, c.width}, std::pow(2 * W, -0.5)),
                         randn({c.mlp_width}, 0.02), randn({c.width, c.mlp_width}, proj_std),
                         randn({c.width}, 0.02)});
  }
  return t;
}

int64_t ClipTextTower::parameter_count() const {
  int64_t n = token_embedding_.numel() + positional_embedding_.numel() + ln_final_w_.numel() +
              ln_final_b_.numel() + text_projection_.numel();
  for (const Block& b : blocks_)
    for (const auto* t : {&b.ln1_w, &b.ln1_b, &b.in_w, &b.in_b, &b.out_w, &b.out_b, &b.ln2_w,
                          &b.ln2_b, &b.fc_w, &b.fc_b, &b.proj_w, &b.proj_b})
      n += t->numel();
  return n;
}

io::SafeTensors ClipTextTower::to_safetensors(const std::string& prefix, bool f16) const {
  io::SafeTensors st;
  auto put = [&](const std::string& n, const torch::Tensor& t) {
    const torch::Tensor c = t.contiguous().to(f16 ? torch::kFloat16 : torch::kFloat32);
    io::TensorData d;
    d.dtype = f16 ? io::DType::kF16 : io::DType::kF32;
    d.shape.assign(c.sizes().begin(), c.sizes().end());
    d.bytes.assign(static_cast<const char*>(c.data_ptr()), c.numel() * c.element_size());
    st.add(prefix + n, std::move(d));
  };
  put("positional_embedding", positional_embedding_);
  put("text_projection", text_projection_);
  put("token_embedding.weight", token_embedding_);
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const Block& b = blocks_[i];
    const std::string p = "transformer.resblocks." + std::to_string(i) + ".";
    put(p + "attn.in_proj_weight", b.in_w);
    put(p + "attn.in_proj_bias", b.in_b);
    put(p + "attn.out_proj.weight", b.out_w);
    put(p + "attn.out_proj.bias", b.out_b);
    put(p + "ln_1.weight", b.ln1_w);
    put(p + "ln_1.bias", b.ln1_b);
    put(p + "mlp.c_fc.weight", b.fc_w);
    put(p + "mlp.c_fc.bias", b.fc_b);
    put(p + "mlp.c_proj.weight", b.proj_w);
    put(p + "mlp.c_proj.bias", b.proj_b);
    put(p + "ln_2.weight", b.ln2_w);
    put(p + "ln_2.bias", b.ln2_b);
  }
  put("ln_final.weight", ln_final_w_);
  put("ln_final.bias", ln_final_b_);
  return st;
}

torch::Tensor ClipTextTower::encode_tokens(const torch::Tensor& tokens, bool prefix_cut,
                                           ClipTrace* trace) const {
  torch::NoGradGuard no_grad;
  const int64_t C = config_.context_length, W = config_.width, H = config_.heads, hd = W / H;
  if (tokens.dim() != 2 || tokens.size(1) != C || tokens.scalar_type() != torch::kInt64)
    throw_invalid("CLIP text tower: tokens must be int64 [N, " + std::to_string(C) + "]");
  const int64_t N = tokens.size(0);
  if (N == 0) return torch::zeros({0, config_.embed_dim}, torch::kFloat32);
  if (tokens.min().item<int64_t>() < 0 || tokens.max().item<int64_t>() >= config_.vocab_size)
    throw_invalid("CLIP text tower: a token id is outside the vocabulary of " +
                  std::to_string(config_.vocab_size));
  // The end token is the largest id; argmax gives its first position, as CLIP pools.
  const torch::Tensor eot = tokens.argmax(1);
  const int64_t L = prefix_cut && trace == nullptr ? eot.max().item<int64_t>() + 1 : C;
  const torch::Tensor ids = tokens.narrow(1, 0, L).reshape({-1});
  torch::Tensor x =
      token_embedding_.index_select(0, ids).view({N, L, W}) + positional_embedding_.narrow(0, 0, L);
  if (trace) (*trace)["x_embed"] = x;
  const torch::Tensor mask =
      torch::full({L, L}, -std::numeric_limits<float>::infinity(), torch::kFloat32).triu(1);
  const double scale = 1.0 / std::sqrt(static_cast<double>(hd));
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const Block& b = blocks_[i];
    const std::string p = "block" + std::to_string(i);
    const torch::Tensor h = torch::layer_norm(x, {W}, b.ln1_w, b.ln1_b, kLayerNormEps);
    const torch::Tensor qkv = torch::linear(h, b.in_w, b.in_b);  // [N, L, 3W]
    auto heads = [&](int64_t k) {
      return qkv.narrow(2, k * W, W).view({N, L, H, hd}).transpose(1, 2);  // [N, H, L, hd]
    };
    const torch::Tensor q = heads(0) * scale, k = heads(1), v = heads(2);
    const torch::Tensor a = torch::softmax(torch::matmul(q, k.transpose(-2, -1)) + mask, -1);
    const torch::Tensor o = torch::matmul(a, v).transpose(1, 2).reshape({N, L, W});
    const torch::Tensor attn = torch::linear(o, b.out_w, b.out_b);
    x = x + attn;
    const torch::Tensor h2 = torch::layer_norm(x, {W}, b.ln2_w, b.ln2_b, kLayerNormEps);
    const torch::Tensor f = torch::linear(h2, b.fc_w, b.fc_b);
    const torch::Tensor mlp = torch::linear(f * torch::sigmoid(1.702 * f), b.proj_w, b.proj_b);
    x = x + mlp;
    if (trace && i == 0) {
      (*trace)[p + ".ln_1_out"] = h;
      (*trace)[p + ".attn_out"] = attn;
      (*trace)[p + ".ln_2_out"] = h2;
      (*trace)[p + ".mlp_c_fc_out"] = f;
      (*trace)[p + ".mlp_out"] = mlp;
    }
    if (trace) (*trace)[p + "_out"] = x;
  }
  torch::Tensor x_eot = x.index({torch::arange(N), eot});  // [N, W]
  if (trace)
    (*trace)["ln_final_out"] = torch::layer_norm(x, {W}, ln_final_w_, ln_final_b_, kLayerNormEps);
  // LayerNorm is per position, so normalising only the pooled rows is the same.
  x_eot = torch::layer_norm(x_eot, {W}, ln_final_w_, ln_final_b_, kLayerNormEps);
  const torch::Tensor emb = torch::matmul(x_eot, text_projection_);
  if (trace) {
    (*trace)["x_eot"] = x_eot;
    (*trace)["emb"] = emb;
  }
  return emb.contiguous();
}

// ---------------------------------------------------------------------------------------------

ClipTextEncoder::ClipTextEncoder(text::ClipTokenizer tokenizer, ClipTextTower tower,
                                 size_t cache_capacity)
    : tokenizer_(std::move(tokenizer)), tower_(std::move(tower)), capacity_(cache_capacity) {
  const ClipTextConfig& c = tower_.config();
  if (tokenizer_.vocab_size() != c.vocab_size)
    throw_invalid("CLIP: the tokenizer has " + std::to_string(tokenizer_.vocab_size()) +
                  " ids but the text tower's token_embedding has " + std::to_string(c.vocab_size) +
                  " rows");
}

std::vector<int64_t> ClipTextEncoder::tokenize(const std::string& text) const {
  return tokenizer_.tokenize(text, tower_.config().context_length);
}

int ClipTextEncoder::truncated_tokens(const std::string& text) const {
  const int fit = tower_.config().context_length - 2;
  return std::max(0, static_cast<int>(tokenizer_.encode(text).size()) - fit);
}

size_t ClipTextEncoder::computed_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return computed_;
}

torch::Tensor ClipTextEncoder::embed(const std::vector<std::string>& texts) const {
  const int64_t E = tower_.config().embed_dim, C = tower_.config().context_length;
  std::lock_guard<std::mutex> lock(mu_);
  // This call's rows: cache hits, then the distinct misses.
  std::unordered_map<std::string, std::vector<float>> rows;
  std::vector<std::pair<int64_t, std::string>> missing;  // (eot, text)
  std::unordered_map<std::string, std::vector<int64_t>> ids;
  for (const std::string& t : texts) {
    if (rows.count(t) || ids.count(t)) continue;
    auto it = cache_.find(t);
    if (it != cache_.end()) {
      rows[t] = it->second.emb;
      lru_.splice(lru_.begin(), lru_, it->second.pos);
      continue;
    }
    std::vector<int64_t> tok = tokenize(t);
    const int64_t eot = std::max_element(tok.begin(), tok.end()) - tok.begin();
    missing.emplace_back(eot, t);
    ids[t] = std::move(tok);
  }
  // One forward per text, over its own prefix 0..eot: a text's embedding is then the same bits
  // whatever else is encoded with it or sits in the cache (batching texts of other lengths
  // changes the GEMM shapes, and so the last bits), so the same job gives the same motion.
  for (const auto& [eot, t] : missing) {
    torch::Tensor tok = torch::from_blob(ids[t].data(), {1, C}, torch::kInt64);
    const torch::Tensor emb = tower_.encode_tokens(tok, true);
    const float* p = emb.data_ptr<float>();
    rows[t].assign(p, p + E);
    ++computed_;
  }
  torch::Tensor out = torch::empty({static_cast<int64_t>(texts.size()), E}, torch::kFloat32);
  float* dst = out.data_ptr<float>();
  for (size_t i = 0; i < texts.size(); ++i)
    std::memcpy(dst + i * E, rows[texts[i]].data(), static_cast<size_t>(E) * sizeof(float));
  // Remember the new rows, dropping the least recently used beyond the capacity.
  for (const auto& [eot, t] : missing) {
    if (capacity_ == 0) break;
    lru_.push_front(t);
    cache_[t] = Entry{rows[t], lru_.begin()};
    while (cache_.size() > capacity_) {
      cache_.erase(lru_.back());
      lru_.pop_back();
    }
  }
  return out;
}

TextTokens ClipTextEncoder::encode(const std::vector<std::string>& texts) const {
  const int64_t n = static_cast<int64_t>(texts.size());
  torch::Tensor emb = embed(texts);
  return TextTokens{emb.view({n, 1, dim()}), torch::ones({n, 1}, torch::kBool)};
}

std::unique_ptr<ClipTextEncoder> clip_text_encoder_from(const ModelFile& file,
                                                        const std::string& label) {
  if (!file.clip) throw_format(label + ": a \"clip\" text encoder needs the metadata \"clip\"");
  if (!file.tensors.has(kClipBpeTensor))
    throw_format(label + ": the CLIP model lacks the tensor \"" + std::string(kClipBpeTensor) +
                 "\" (the BPE merges)");
  const std::string& merges = file.tensors.get(kClipBpeTensor).bytes;
  text::ClipTokenizer tok =
      text::ClipTokenizer::from_merges_text(merges, label + " tensor " + kClipBpeTensor);
  ClipTextTower tower(*file.clip, file.tensors, kClipPrefix);
  return std::make_unique<ClipTextEncoder>(std::move(tok), std::move(tower));
}

}  // namespace stmc::model
