// A model file with the CLIP text tower inside (text_encoder.kind "clip"): `stmc convert`'s
// conversion of the golden reference denoiser + TorchScript CLIP archive, its validation, the
// encoder's golden embeddings through the real tokenizer, the text cache and the Engine on texts
// that are in no table.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "model/clip_text_encoder.h"
#include "model/clip_weights.h"
#include "model/glove_text_encoder.h"
#include "model/model_file.h"
#include "model/reference_converter.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/timeline.h"
#include "test_support.h"

namespace fs = std::filesystem;
using stmc::model::ClipTextEncoder;
using stmc::model::ModelFile;
using stmc::test::error_message_of;

namespace {

std::string formats(const std::string& rel) {
  return stmc::test::golden_path("clip/formats/" + rel);
}

stmc::model::ConvertOptions golden_options() {
  stmc::model::ConvertOptions o;
  o.input = formats("mdm/denoiser.pt");
  o.config = formats("mdm/config.json");
  o.clip = formats("clip_jit.pt");
  // Issue 19's command as given: no --clip-heads (the 32-wide tower's 4 heads come from the
  // traced archive's MultiheadAttention code + constants.pkl), no --bpe (the merges lie one folder
  // above formats/clip_jit.pt).
  o.clip_heads = 0;
  o.bpe.clear();
  return o;
}

std::string golden_bpe() {
  return stmc::test::golden_path("clip/bpe_simple_vocab_16e6.txt.gz");
}

// Converted once for the whole binary.
const std::string& converted_model() {
  static const std::string path = [] {
    const std::string p = stmc::test::temp_dir("clip_model") + "/m.safetensors";
    const auto r = stmc::model::convert_reference(golden_options());
    r.model.save(p);
    return p;
  }();
  return path;
}

}  // namespace

TEST(ClipModel, ConvertedFileCarriesTheTowerAndMerges) {
  const ModelFile f = ModelFile::load(converted_model());
  EXPECT_EQ(f.text_encoder.kind, "clip");
  ASSERT_TRUE(f.clip.has_value());
  EXPECT_EQ(f.clip->heads, 4);
  EXPECT_EQ(f.clip->width, 32);
  EXPECT_EQ(f.clip->embed_dim, f.architecture.tx_dim);
  // The archive's fp16 weights are stored as they are; the denoiser stays F32.
  EXPECT_EQ(f.tensors.get("clip.token_embedding.weight").dtype, stmc::io::DType::kF16);
  EXPECT_EQ(f.tensors.get("denoiser.registers").dtype, stmc::io::DType::kF32);
  const auto& bpe = f.tensors.get(stmc::model::kClipBpeTensor);
  EXPECT_EQ(bpe.dtype, stmc::io::DType::kU8);
  EXPECT_LT(bpe.bytes.size(), 600000u);  // the used merges only, not the file's 3.2 MB
  std::printf("[ clip    ] model file %s: %ju bytes, merges %zu bytes\n", converted_model().c_str(),
              static_cast<uintmax_t>(fs::file_size(converted_model())), bpe.bytes.size());
}

TEST(ClipModel, HeadsFromTheTracedArchivesCodeAndMergesFromItsParentFolder) {
  const auto r = stmc::model::convert_reference(golden_options());
  ASSERT_TRUE(r.model.clip.has_value());
  EXPECT_EQ(r.model.clip->heads, 4);
  std::string all;
  for (const auto& n : r.notes) all += n + "\n";
  EXPECT_NE(all.find("4 heads from " + formats("clip_jit.pt") +
                     " TorchScript code (head_dim = "
                     "embed_dim / CONSTANTS.c4 = 4"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("BPE merges from " + fs::path(golden_bpe()).lexically_normal().string()),
            std::string::npos)
      << all;
  // --clip-heads still wins over the archive's code.
  auto o = golden_options();
  o.clip_heads = 8;
  const auto r8 = stmc::model::convert_reference(o);
  EXPECT_EQ(r8.model.clip->heads, 8);
  // The plain reader agrees.
  EXPECT_EQ(stmc::model::read_clip_text_weights(formats("clip_jit.pt")).config.heads, 4);
}

TEST(ClipModel, EncoderGivesTheArchivesGoldenEmbeddings) {
  const ModelFile f = ModelFile::load(converted_model());
  const auto enc = stmc::model::embedded_text_encoder(f, converted_model());
  const auto* clip = dynamic_cast<const ClipTextEncoder*>(enc.get());
  ASSERT_NE(clip, nullptr);
  const auto g = nlohmann::json::parse(stmc::core::read_file(formats("golden.json")));
  const std::vector<std::string> texts = g["texts"].get<std::vector<std::string>>();
  const torch::Tensor emb = clip->embed(texts);
  double worst = 0;
  for (size_t i = 0; i < texts.size(); ++i) {
    EXPECT_EQ(clip->tokenize(texts[i]), g["tokens"][i].get<std::vector<int64_t>>()) << texts[i];
    for (int64_t j = 0; j < emb.size(1); ++j)
      worst = std::max(worst, std::abs(emb[static_cast<int64_t>(i)][j].item<double>() -
                                       g["emb_fp16_weights"][i][j].get<double>()));
  }
  EXPECT_LE(worst, 1e-4);
  std::printf(
      "[ golden  ] %zu texts tokenized + encoded from the model file: max |diff| vs "
      "emb_fp16_weights %.2e\n",
      texts.size(), worst);
  const stmc::model::TextTokens t = enc->encode({"walk forwards", ""});
  EXPECT_EQ(t.tokens.sizes(), (std::vector<int64_t>{2, 1, f.architecture.tx_dim}));
  EXPECT_TRUE(t.mask.all().item<bool>());
}

TEST(ClipModel, EachDistinctTextIsEncodedOnceAndTheCacheIsBounded) {
  const ModelFile f = ModelFile::load(converted_model());
  auto tok = stmc::text::ClipTokenizer::from_gz_file(golden_bpe());
  ClipTextEncoder enc(tok, stmc::model::ClipTextTower(*f.clip, f.tensors, "clip."), 2);
  const torch::Tensor a = enc.embed({"walk", "run", "walk", "walk"});
  EXPECT_EQ(enc.computed_count(), 2u);
  EXPECT_TRUE(torch::equal(a[0], a[2]));
  enc.embed({"run", "walk"});
  EXPECT_EQ(enc.computed_count(), 2u);  // both cached
  enc.embed({"jump"});                  // evicts the least recently used ("run")
  EXPECT_EQ(enc.computed_count(), 3u);
  enc.embed({"walk"});
  EXPECT_EQ(enc.computed_count(), 3u);
  const torch::Tensor r = enc.embed({"run"});
  EXPECT_EQ(enc.computed_count(), 4u);
  EXPECT_TRUE(torch::equal(r[0], a[1]));  // recomputed, same values
}

TEST(ClipModel, EngineGeneratesTextsInNoTable) {
  stmc::Engine engine = stmc::Engine::load(converted_model());
  const auto tl = stmc::parse_timelines(
      "a person juggles three flaming torches # 0 # 3 # legs\n"
      "waves like a windmill # 1 # 2.5 # right arm\n",
      "T.txt");
  stmc::GenerateOptions o;
  o.sampler = stmc::SamplerKind::kDdim;
  o.steps = 4;
  const stmc::Motion m = engine.generate(tl.front(), o);
  EXPECT_EQ(m.n_frames, 60);
  EXPECT_TRUE(engine.text_warnings(tl.front()).empty());
  std::string long_text = "stumble";
  for (int i = 0; i < 40; ++i) long_text += " and then";
  const auto tl2 = stmc::parse_timelines(long_text + " # 0 # 2 # legs\n", "long.txt");
  const auto w = engine.text_warnings(tl2.front());
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("beyond CLIP's 77-token context"), std::string::npos) << w[0];
}

TEST(ClipModel, ConvertAndLoadErrors) {
  // Tower A (embed_dim 64) on a denoiser with tx_dim 16.
  auto o = golden_options();
  o.clip = stmc::test::golden_path("clip/clip_text_w32.safetensors");
  o.clip_heads = 0;
  EXPECT_NE(error_message_of([&] { stmc::model::convert_reference(o); }).find("tx_dim 16"),
            std::string::npos);
  o = golden_options();
  {  // a copy of the archive with no merges beside it or one folder up
    const std::string d = stmc::test::temp_dir("clip_nobpe") + "/a";
    fs::create_directories(d);
    fs::copy_file(o.clip, d + "/clip_jit.pt", fs::copy_options::overwrite_existing);
    o.clip = d + "/clip_jit.pt";
    o.clip_heads = 4;
  }
  EXPECT_NE(error_message_of([&] { stmc::model::convert_reference(o); }).find("--bpe"),
            std::string::npos);
  o = golden_options();
  o.text_table = stmc::test::golden_path("text_embeddings.safetensors");
  EXPECT_NE(
      error_message_of([&] { stmc::model::convert_reference(o); }).find("--text-table and --clip"),
      std::string::npos);

  // A model file missing one tower tensor, without its merges, with a wrong embed_dim.
  const ModelFile good = ModelFile::load(converted_model());
  const std::string dir = stmc::test::temp_dir("clip_bad_model");
  auto without = [&](const std::string& drop) {
    ModelFile m = good;
    stmc::io::SafeTensors st;
    for (const auto& n : good.tensors.names())
      if (n != drop) st.add(n, good.tensors.get(n));
    m.tensors = st;
    return m;
  };
  const std::string missing = "clip.transformer.resblocks.1.attn.in_proj_bias";
  without(missing).to_safetensors().save(dir + "/missing.safetensors");
  EXPECT_NE(error_message_of([&] { ModelFile::load(dir + "/missing.safetensors"); }).find(missing),
            std::string::npos);
  without(stmc::model::kClipBpeTensor).to_safetensors().save(dir + "/nobpe.safetensors");
  EXPECT_NE(
      error_message_of([&] { ModelFile::load(dir + "/nobpe.safetensors"); }).find("bpe_merges"),
      std::string::npos);
  ModelFile wrong = good;
  wrong.clip->embed_dim = 32;
  wrong.to_safetensors().save(dir + "/dim.safetensors");
  EXPECT_NE(error_message_of([&] { ModelFile::load(dir + "/dim.safetensors"); }).find("embed_dim"),
            std::string::npos);
  ModelFile heads = good;
  heads.clip->heads = 5;
  heads.to_safetensors().save(dir + "/heads.safetensors");
  EXPECT_NE(error_message_of([&] { ModelFile::load(dir + "/heads.safetensors"); }).find("5 heads"),
            std::string::npos);
}
