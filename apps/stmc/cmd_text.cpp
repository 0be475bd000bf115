// `stmc text encode --model FILE TEXT...`: what a model's text encoder makes of texts, one JSON
// object per line, for inspection and scripting:
//   CLIP models (text_encoder.kind "clip"): {"text", "tokens" (clip.tokenize: 77 ids),
//     "embedding" (the raw encode_text output, before the model's text normalizer)};
//   GloVe-word models ("glove-words"): {"text", "tokens" (vocabulary ids, -1 = unknown word),
//     "words", "embedding" (one vector per token)};
//   table models: {"text", "tokens": null, "embedding" (the table's rows)}.
#if defined(STMC_WITH_TORCH)
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.h"
#include "model/clip_text_encoder.h"
#include "model/glove_text_encoder.h"
#include "model/model_file.h"
#include "stmc/shipped_models.h"
#include "text/tokenizer.h"

namespace {

struct TextArgs {
  std::string model, text_table;
  std::vector<std::string> texts;
};

nlohmann::json rows_json(const torch::Tensor& rows) {  // [K, D] -> [[...], ...]
  const torch::Tensor r = rows.contiguous().to(torch::kFloat32);
  nlohmann::json out = nlohmann::json::array();
  for (int64_t k = 0; k < r.size(0); ++k) {
    const float* p = r[k].data_ptr<float>();
    nlohmann::json row = nlohmann::json::array();
    for (int64_t j = 0; j < r.size(1); ++j) row.push_back(static_cast<double>(p[j]));
    out.push_back(std::move(row));
  }
  return out;
}

int run_encode(const TextArgs& a) {
  const std::string path = a.model.empty() ? stmc::default_generator_model() : a.model;
  const stmc::model::ModelFile file = stmc::model::ModelFile::load(path);
  std::unique_ptr<stmc::model::TextEncoder> enc;
  if (!a.text_table.empty())
    enc =
        std::make_unique<stmc::model::TableTextEncoder>(stmc::model::TextTable::load(a.text_table));
  else
    enc = stmc::model::embedded_text_encoder(file, path);
  const auto* clip = dynamic_cast<const stmc::model::ClipTextEncoder*>(enc.get());
  const auto* glove = dynamic_cast<const stmc::model::GloveTextEncoder*>(enc.get());
  // Everything is computed before anything is printed (a bad text prints nothing).
  const stmc::model::TextTokens t = enc->encode(a.texts);
  std::string out;
  for (size_t i = 0; i < a.texts.size(); ++i) {
    const int64_t n = static_cast<int64_t>(i);
    nlohmann::ordered_json j = {{"text", a.texts[i]}};
    const torch::Tensor mask = t.mask[n];
    const torch::Tensor rows = t.tokens[n].index({mask});
    if (clip) {
      j["tokens"] = clip->tokenize(a.texts[i]);
      j["embedding"] = rows_json(rows)[0];
    } else if (glove) {
      const auto e = stmc::text::encode_text(glove->vocabulary(), a.texts[i],
                                             static_cast<int>(glove->max_tokens()));
      nlohmann::json ids = nlohmann::json::array();
      for (int id : e.ids) ids.push_back(id == stmc::text::kUnknownToken ? -1 : id);
      j["tokens"] = ids;
      j["words"] = e.tokens;
      j["embedding"] = rows_json(rows);
    } else {
      j["tokens"] = nullptr;
      j["embedding"] = rows.size(0) == 1 ? rows_json(rows)[0] : rows_json(rows);
    }
    out += j.dump() + "\n";
  }
  std::fputs(out.c_str(), stdout);
  return 0;
}

STMC_REGISTER_COMMAND("text", "Inspect a model's text encoder (encode)", [](CLI::App* sub) {
  auto a = std::make_shared<TextArgs>();
  sub->require_subcommand(1);
  CLI::App* encode = sub->add_subcommand(
      "encode", "Print the tokens and raw embedding of texts, one JSON object per line");
  encode->add_option("texts", a->texts, "texts to encode")->required();
  encode->add_option("--model", a->model, "model file (default: the shipped one)")
      ->check(CLI::ExistingFile);
  encode
      ->add_option("--text-table", a->text_table,
                   "a precomputed embeddings table instead of the model's encoder")
      ->check(CLI::ExistingFile);
  return [a]() -> int { return run_encode(*a); };
});

}  // namespace

#endif  // STMC_WITH_TORCH
