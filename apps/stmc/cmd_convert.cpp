// `stmc convert`: the reference's released run folder (or a bare state dict) -> our model file.
// The model code (strict check against the module) is in the libtorch part of the build.
#if defined(STMC_WITH_TORCH)
#include <cstdio>

#include "command.h"
#include "model/reference_converter.h"

namespace {

STMC_REGISTER_COMMAND(
    "convert", "Convert a reference MDM-SMPL run folder or checkpoint into an stmc model file",
    [](CLI::App* sub) {
      auto o = std::make_shared<stmc::model::ConvertOptions>();
      auto out = std::make_shared<std::string>();
      sub->add_option("input", o->input,
                      "Run folder (config.json, logs/checkpoints/*.ckpt, motion_stats/, "
                      "text_stats/) or a .pt/.ckpt/.safetensors state dict")
          ->required();
      sub->add_option("-o,--output", *out, "Model file to write (.safetensors)")->required();
      sub->add_option("--config", o->config,
                      "config.json of the run, or an architecture JSON (default: the run "
                      "folder's; a bare state dict without it has its architecture inferred)");
      sub->add_option("--ckpt", o->ckpt, "Checkpoint name in logs/checkpoints/ (default: last)");
      sub->add_option("--text-table", o->text_table,
                      "Precomputed text embeddings to embed (safetensors with 'emb')");
      sub->add_option("--text-table-texts", o->text_table_texts,
                      "The table's texts JSON (default: beside the table, or its metadata)");
      sub->add_option("--clip", o->clip,
                      "CLIP text tower to embed, so any text works: OpenAI's ViT-B-32.pt, a "
                      "state-dict .pt, or OpenAI / Hugging Face safetensors");
      sub->add_option("--clip-heads", o->clip_heads,
                      "Attention heads of the CLIP tower (default: from the file, else width/64)");
      sub->add_option("--bpe", o->bpe,
                      "CLIP's bpe_simple_vocab_16e6.txt.gz (github.com/openai/CLIP; default: "
                      "beside the --clip file, else in its parent folder)");
      return [o, out] {
        const auto r = stmc::model::convert_reference(*o);
        r.model.save(*out);
        for (const auto& n : r.notes) std::fprintf(stderr, "note: %s\n", n.c_str());
        const auto& a = r.model.architecture;
        std::printf(
            "wrote %s: MDM-SMPL latent %d, %d layers, %d heads, ff %d, %zu tensors%s\n",
            out->c_str(), a.latent_dim, a.num_layers, a.num_heads, a.ff_size,
            r.model.tensors.names().size(),
            r.model.text_table
                ? (", " + std::to_string(r.model.text_table->size()) + " embedded texts").c_str()
            : r.model.clip ? ", CLIP text encoder"
                           : "");
        return 0;
      };
    });

}  // namespace

#endif  // STMC_WITH_TORCH
