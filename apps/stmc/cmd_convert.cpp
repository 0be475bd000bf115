// `stmc convert`: the reference's released run folder (or a bare state dict) -> our model file;
// or one of our model files -> a copy with other sampling defaults (--guidance, --sampler,
// --switch-t, --context). The model code (strict check against the module) is in the libtorch part
// of the build.
#if defined(STMC_WITH_TORCH)
#include <cstdio>
#include <filesystem>
#include <optional>

#include "command.h"
#include "io/safetensors.h"
#include "model/reference_converter.h"
#include "stmc/engine.h"

namespace {

struct SamplingDefaults {
  std::optional<double> guidance;
  std::string sampler;
  int switch_t = 0;
  std::string context;
};

// The file, read once, when `path` is one of our model files (metadata "format").
std::optional<stmc::io::SafeTensors> stmc_model_file(const std::string& path) {
  if (!std::filesystem::is_regular_file(path) || path.size() < 12 ||
      path.compare(path.size() - 12, 12, ".safetensors") != 0)
    return std::nullopt;
  auto st = stmc::io::SafeTensors::load(path);
  const auto f = st.metadata().find("format");
  if (f == st.metadata().end() || f->second != stmc::model::kModelFormat) return std::nullopt;
  return st;
}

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
      auto sd = std::make_shared<SamplingDefaults>();
      sub->add_option_function<double>(
             "--guidance", [sd](const double& w) { sd->guidance = w; },
             "Store this classifier-free guidance weight as the model's default")
          ->check(CLI::Range(0.0, stmc::kMaxGuidance));
      sub->add_option("--sampler", sd->sampler,
                      "Store this sampler (ddpm, ddim, ddpm-textbook, hybrid) as the model's "
                      "default");
      sub->add_option("--switch-t", sd->switch_t,
                      "Store this hybrid switch step as the model's default")
          ->check(CLI::Range(1, 100000));
      sub->add_option("--context", sd->context,
                      "Store this crop context (shared, own) as the model's default")
          ->check(CLI::IsMember({"shared", "own"}));
      return [o, out, sd] {
        // An stmc model file is copied with new sampling defaults; anything else is converted.
        stmc::model::ConvertResult r;
        if (const auto st = stmc_model_file(o->input)) {
          r.model = stmc::model::ModelFile::parse(*st, o->input);
          r.notes.push_back(
              "input is an stmc model file: copied, with the sampling defaults "
              "given here");
        } else {
          r = stmc::model::convert_reference(*o);
        }
        if (sd->guidance) r.model.sampling.guidance = *sd->guidance;
        if (!sd->sampler.empty()) {
          stmc::parse_sampler_kind(sd->sampler);  // the name, checked
          r.model.sampling.sampler = sd->sampler;
        }
        if (sd->switch_t > 0) r.model.sampling.switch_t = sd->switch_t;
        if (!sd->context.empty()) r.model.sampling.context = sd->context;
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
