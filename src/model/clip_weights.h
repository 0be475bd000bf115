// The CLIP text tower's weights (OpenAI CLIP `encode_text`, spec §7), read natively from the
// forms users have, torch-free (the convert command needs no libtorch header):
//  - OpenAI's TorchScript archive (`ViT-B-32.pt`: a zip whose <root>/data.pkl pickles the module
//    tree; only the pickled attributes are read, never the archive's code/);
//  - a plain state dict `.pt` (torch.save(model.state_dict())), OpenAI names;
//  - safetensors in OpenAI names, or in Hugging Face names (`openai/clip-vit-base-patch32`:
//    q/k/v split, `text_projection.weight` transposed).
// Every form is returned in OpenAI's state-dict names with their dtype (F16 or F32). Image-side
// and other keys (visual.*, vision_model.*, logit_scale, position_ids, ...) are skipped.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/safetensors.h"
#include "model/mdm_config.h"

namespace stmc::model {

// Model-file names (docs/model-format.md): the tower under "clip." in OpenAI names, the BPE
// merges text (bpe_simple_vocab_16e6.txt, UTF-8) as a U8 tensor.
inline constexpr const char* kClipKind = "clip";
inline constexpr const char* kClipPrefix = "clip.";
inline constexpr const char* kClipBpeTensor = "clip.bpe_merges";

// The text tower's sizes. All but `heads` are read from the weights' shapes.
struct ClipTextConfig {
  int vocab_size = 49408;
  int context_length = 77;
  int width = 512;
  int heads = 8;
  int layers = 12;
  int mlp_width = 2048;
  int embed_dim = 512;

  nlohmann::json to_json() const;
  // Strict: unknown or missing fields and inconsistent sizes are errors naming `where`.
  static ClipTextConfig from_json(const nlohmann::json& j, const std::string& where);
  void validate(const std::string& where) const;
  // The real ViT-B/32 text side (width 512, 8 heads, 12 layers, embed 512).
  bool is_vit_b32() const;
};

// OpenAI state-dict names and shapes of the text tower, in state_dict() order.
TensorShapes clip_text_shapes(const ClipTextConfig& config, const std::string& prefix = "");

// The head count when the weights do not say it: `given` (checked) when set, else OpenAI's
// build_model rule heads = width / 64 when width is a multiple of 64, else an error asking for
// --clip-heads. `why` says which rule was used.
int resolve_clip_heads(int width, std::optional<int> given, const std::string& given_by,
                       const std::string& label, std::string& why);

// The sizes from OpenAI-named tensors under `prefix` (token_embedding [V, W],
// positional_embedding [C, W], text_projection [W, E], mlp.c_fc [M, W], resblocks counted),
// with the given head count. Missing tensors are named.
ClipTextConfig infer_clip_text_config(const io::SafeTensors& tensors, const std::string& prefix,
                                      std::optional<int> heads, const std::string& heads_by,
                                      const std::string& label, std::string& heads_why);

struct ClipTextWeights {
  ClipTextConfig config;
  io::SafeTensors tensors;  // OpenAI names, no prefix, F16 or F32 as stored
  std::string form;         // "torchscript", "state-dict", "safetensors-openai", "safetensors-hf"
  std::vector<std::string> notes;  // e.g. how the head count was chosen, keys skipped
};

// Reads `path` in any of the forms above. `heads` (--clip-heads) overrides the count; without it
// the count comes from the file (safetensors __metadata__ "transformer_heads", a Hugging Face
// config.json beside the file: text_config.num_attention_heads; a traced TorchScript archive:
// the constant its text-tower MultiheadAttention code divides embed_dim by, from constants.pkl)
// or width / 64. Missing,
// unexpected or mis-shaped tensors: Error(kFormat) naming the file and tensor (in the file's own
// names).
ClipTextWeights read_clip_text_weights(const std::string& path, std::optional<int> heads = {});

// The same from tensors already in memory (OpenAI or Hugging Face names, detected).
ClipTextWeights clip_text_weights_from(const io::SafeTensors& tensors, const std::string& label,
                                       std::optional<int> heads = {});

// F32 tensors whose every value is exactly an IEEE half are stored as F16 (lossless: the real
// CLIP weights are fp16 values, also in Hugging Face's fp32 files); others are kept as they are.
// Returns the number of tensors converted.
int store_lossless_f16(io::SafeTensors& tensors);

}  // namespace stmc::model
