// OpenAI CLIP's text tower (`CLIP.encode_text`, spec §7) in libtorch, computed in float32
// whatever the storage dtype (F16 weights are widened at load), and the TextEncoder of models
// with text_encoder.kind "clip" (docs/model-format.md): BPE tokens (text::ClipTokenizer) ->
// token + positional embedding -> pre-LN residual blocks (causal self-attention, QuickGELU MLP)
// -> ln_final at the first end token -> @ text_projection. One token per text ([N, 1, E]), the
// raw, not L2-normalized embedding; the model's text normalizer is applied by the caller.
#pragma once

#include <torch/torch.h>

#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "io/safetensors.h"
#include "model/clip_weights.h"
#include "model/model_file.h"
#include "model/text_encoder.h"
#include "text/clip_tokenizer.h"

namespace stmc::model {

// Activations of one forward, batch-first, named as in the golden intermediates file
// (x_embed, block0.ln_1_out, block0.attn_out, ..., blockN_out, ln_final_out, x_eot, emb).
using ClipTrace = std::map<std::string, torch::Tensor>;

class ClipTextTower {
 public:
  // `tensors` holds the OpenAI names under `prefix`, already checked against `config`.
  ClipTextTower(const ClipTextConfig& config, const io::SafeTensors& tensors,
                const std::string& prefix);
  // Random weights of the given size (benchmarks), CLIP's initialisation scales.
  static ClipTextTower random(const ClipTextConfig& config, uint64_t seed);

  // tokens: [N, context_length] int64, each row holding its end token (the largest id, found by
  // argmax as CLIP does). Returns [N, embed_dim] float32. `prefix_cut`: run only positions
  // 0..max(eot) of the batch (the causal mask makes later positions irrelevant to the eot row);
  // false runs all context_length positions like the reference. `trace` (when set) receives
  // the activations (full length, no cut).
  torch::Tensor encode_tokens(const torch::Tensor& tokens, bool prefix_cut = true,
                              ClipTrace* trace = nullptr) const;

  const ClipTextConfig& config() const { return config_; }
  int64_t parameter_count() const;
  // The weights in OpenAI names under `prefix` (F16 when `f16`, else F32), e.g. to embed a
  // random tower in a model file.
  io::SafeTensors to_safetensors(const std::string& prefix, bool f16) const;

 private:
  ClipTextTower() = default;
  struct Block {
    torch::Tensor ln1_w, ln1_b, in_w, in_b, out_w, out_b, ln2_w, ln2_b, fc_w, fc_b, proj_w, proj_b;
  };
  ClipTextConfig config_;
  torch::Tensor token_embedding_, positional_embedding_, ln_final_w_, ln_final_b_, text_projection_;
  std::vector<Block> blocks_;
};

class ClipTextEncoder : public TextEncoder {
 public:
  // `cache_capacity`: distinct texts whose embeddings are kept (least recently used dropped),
  // so that a server encodes each popular prompt once.
  ClipTextEncoder(text::ClipTokenizer tokenizer, ClipTextTower tower,
                  size_t cache_capacity = kDefaultCacheCapacity);

  static constexpr size_t kDefaultCacheCapacity = 4096;

  // [N, 1, embed_dim], mask all true ("" is the CLIP embedding of the empty text, the
  // reference's unconditional input). Each distinct text is computed once per call (and kept
  // in the cache), in its own forward over its prefix, so that its bits never depend on the
  // other texts or the cache; never throws for a text (CLIP truncates at 77 tokens like the
  // reference).
  TextTokens encode(const std::vector<std::string>& texts) const override;
  int64_t dim() const override { return tower_.config().embed_dim; }
  int64_t max_tokens() const override { return 1; }

  // The raw encode_text rows [N, embed_dim] (through the cache).
  torch::Tensor embed(const std::vector<std::string>& texts) const;
  // clip.tokenize(text, truncate=True): context_length ids.
  std::vector<int64_t> tokenize(const std::string& text) const;
  // BPE tokens beyond the context (dropped by truncation); 0 when the text fits.
  int truncated_tokens(const std::string& text) const;

  const text::ClipTokenizer& tokenizer() const { return tokenizer_; }
  const ClipTextTower& tower() const { return tower_; }
  // Texts run through the tower so far (cache misses), for tests.
  size_t computed_count() const;

 private:
  text::ClipTokenizer tokenizer_;
  ClipTextTower tower_;
  size_t capacity_;
  mutable std::mutex mu_;
  mutable std::list<std::string> lru_;  // most recent first
  struct Entry {
    std::vector<float> emb;
    std::list<std::string>::iterator pos;
  };
  mutable std::unordered_map<std::string, Entry> cache_;
  mutable size_t computed_ = 0;
};

// The encoder of a model file with text_encoder.kind "clip": the tower under "clip." and the
// tokenizer rebuilt from the embedded merges (clip.bpe_merges).
std::unique_ptr<ClipTextEncoder> clip_text_encoder_from(const ModelFile& file,
                                                        const std::string& label);

}  // namespace stmc::model
