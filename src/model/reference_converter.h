// Turns the reference's released run folder (spec §8) or a plain state dict into our model file.
// Torch-free (native checkpoint readers), so the CLI's convert command needs no libtorch header.
//
// Run folder layout:
//   RUN_DIR/config.json                      fully resolved hydra config (diffusion.denoiser.*)
//   RUN_DIR/logs/checkpoints/<ckpt>.ckpt     Lightning checkpoint, weights under "state_dict"
//   RUN_DIR/motion_stats/{mean,std}.pt       motion normalizer (torch.save(tensor))
//   RUN_DIR/text_stats/{mean,std}.pt         text normalizer
#pragma once

#include <string>
#include <vector>

#include "model/model_file.h"
#include "text/clip_tokenizer.h"

namespace stmc::model {

struct ConvertOptions {
  std::string input;             // a run folder, or a .pt / .ckpt / .safetensors state dict
  std::string config;            // config.json (hydra) or an architecture JSON; "" = run folder's
  std::string ckpt = "last";     // checkpoint name inside logs/checkpoints/
  std::string text_table;        // optional embeddings table to embed (safetensors)
  std::string text_table_texts;  // its texts JSON ("" = beside it / in its metadata)
  // The CLIP text tower to embed (text_encoder.kind "clip", clip_weights.h: ViT-B-32.pt, a
  // state dict .pt, OpenAI or Hugging Face safetensors) and its BPE merges
  // (bpe_simple_vocab_16e6.txt.gz; "" = that name beside the CLIP file, else an error).
  std::string clip;
  int clip_heads = 0;  // 0: from the file, or width / 64
  std::string bpe;
};

inline constexpr const char* kClipBpeFileName = "bpe_simple_vocab_16e6.txt.gz";

struct ConvertResult {
  ModelFile model;
  std::vector<std::string> notes;  // what was assumed or chosen, for the user
};

// Validates everything (throws Error naming the file / tensor / field); writes nothing.
ConvertResult convert_reference(const ConvertOptions& options);

// The architecture and metadata from a reference config.json (keys of spec §8; absent keys keep
// the spec §5 defaults). Fills `notes` with the assumptions made.
void apply_reference_config(const nlohmann::json& config, const std::string& label, ModelFile& m,
                            std::vector<std::string>& notes);

// The merges text to embed: the lines the tokenizer reads (header + 48,894 merges, 0.5 MB of
// the file's 3.2 MB), when it rebuilds from them; else the whole text.
std::string clip_merges_for_model_file(const text::ClipTokenizer& tokenizer);

// Embeds the CLIP text tower of `options.clip` and the merges of `options.bpe` into `m`
// (kind "clip"); the tower's embed_dim must equal the denoiser's tx_dim.
void attach_clip_text_encoder(ModelFile& m, const ConvertOptions& options,
                              std::vector<std::string>& notes);

}  // namespace stmc::model
