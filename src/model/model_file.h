// Our model file (docs/model-format.md): one safetensors file. Tensors keep the reference's
// state-dict names (`denoiser.*`, `motion_normalizer.{mean,std}`, `text_normalizer.{mean,std}`),
// plus an optional embedded text-embedding table (`text_table.emb`, `text_table.length`).
// `__metadata__` holds JSON documents: "architecture", "features", "diffusion",
// "text_encoder", "text_table" (texts), "clip" (the CLIP text tower's sizes), the optional
// "sampling", and the strings "format",
// "format_version", "source".
// Torch-free; the strict tensor check uses the module's own names (mdm_state_dict_shapes).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "io/safetensors.h"
#include "model/clip_weights.h"
#include "model/mdm_config.h"
#include "model/text_table.h"
#include "motion/smplrifke.h"
#include "stmc/engine.h"  // kMaxGuidance

namespace stmc::model {

inline constexpr const char* kModelFormat = "stmc-model";
inline constexpr int kModelFormatVersion = 1;
inline constexpr const char* kTextTablePrefix = "text_table.";
// Word-token models (kind "glove-words", trained by `stmc train`): the vocabulary the text
// encoder needs, "text_vocab.words" (U8, words joined by '\n') and "text_vocab.vectors"
// (F32 [N, dim]), as text::WordVectors::add_to writes them.
inline constexpr const char* kTextVocabPrefix = "text_vocab.";
inline constexpr const char* kGloveWordsKind = "glove-words";

// The motion representation the model was trained on (spec §6).
struct FeatureInfo {
  std::string layout = "smplrifke";
  int nfeats = motion::smplrifke::kNumFeats;
  double fps = 20.0;
};

// The diffusion process (spec §4).
struct DiffusionInfo {
  int timesteps = 100;
  std::string schedule = "cosine";
  double cosine_s = 0.008;
  std::string prediction = "x";  // the network predicts x0
};

// Which text embeddings the model expects (spec §7).
struct TextEncoderInfo {
  // "table": precomputed embeddings looked up by text (embedded in the file or given apart).
  // "glove-words": one token per word (GloVe vectors from the embedded text_vocab.*), "" = no
  // tokens (all masked).
  // "clip": OpenAI CLIP's text tower embedded under "clip." (sizes in metadata "clip") with its
  // BPE merges (clip.bpe_merges): any text, one token per text (clip_text_encoder.h).
  std::string kind = "table";
  // What produced the embeddings; a table given apart must have been made the same way.
  std::string embedding = "clip-vit-b32";  // OpenAI CLIP ViT-B/32 encode_text, not L2-normalized
  int dim = 512;
  int n_tokens = 1;
};

// The CFG weight the reference samples with (spec §3), used when neither the caller nor the
// model file names one.
inline constexpr double kReferenceGuidance = 2.5;

// How the model is meant to be sampled (optional metadata "sampling"): `guidance`, the
// classifier-free guidance weight that generation uses when the caller gives none (chosen for
// this model by evaluation; models/MODEL_CARD.md). Unset: kReferenceGuidance.
// `sampler`: the sampler name generation uses when the caller gives none (one of
// kSamplerNames: stmc::parse_sampler_kind reads them); `switch_t`: the hybrid sampler's switch
// step (DDIM for t >= switch_t), in 1..diffusion.timesteps - 1; `context`: the crop context
// (one of kCropContextNames: stmc::parse_crop_context reads them).
struct SamplingInfo {
  std::optional<double> guidance;
  std::optional<std::string> sampler;
  std::optional<int> switch_t;
  std::optional<std::string> context;
};
inline constexpr const char* kSamplerNames[] = {"ddpm", "ddim", "ddpm-textbook", "hybrid"};
inline constexpr const char* kCropContextNames[] = {"shared", "own"};

struct ModelFile {
  MdmConfig architecture;
  FeatureInfo features;
  DiffusionInfo diffusion;
  TextEncoderInfo text_encoder;
  SamplingInfo sampling;
  std::string source;       // provenance (free text)
  io::SafeTensors tensors;  // reference state-dict names (+ text_table.*)
  std::optional<TextTable> text_table;
  std::optional<ClipTextConfig> clip;  // metadata "clip", kind "clip" only

  // Reads and validates everything: metadata fields, consistency between sections, and the
  // tensors against the architecture (missing/unexpected/mis-shaped ones named).
  static ModelFile load(const std::string& path);
  static ModelFile parse(const io::SafeTensors& st, const std::string& label);
  // sampling.guidance, else kReferenceGuidance.
  double default_guidance() const { return sampling.guidance.value_or(kReferenceGuidance); }
  // Validates, then writes atomically.
  void save(const std::string& path) const;
  io::SafeTensors to_safetensors() const;
  void validate(const std::string& label) const;
};

}  // namespace stmc::model
