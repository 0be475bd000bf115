// The CLIP text tower against the golden encode_text outputs (../shared/golden/clip, discovered
// from the files: every encode_text*.safetensors with the tower its metadata names, every
// intermediates_*.safetensors), the three weight forms of clip/formats/ against golden.json,
// and the readers' errors on corrupted fixtures made here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "io/torch_checkpoint.h"
#include "model/clip_text_encoder.h"
#include "model/clip_weights.h"
#include "stmc/error.h"
#include "test_support.h"

namespace fs = std::filesystem;
using stmc::io::SafeTensors;
using stmc::io::TensorData;
using stmc::model::ClipTextTower;
using stmc::model::ClipTextWeights;
using stmc::model::read_clip_text_weights;
using stmc::test::error_message_of;

namespace {

// Tolerances of the golden README (fp32 port vs torch fp32: about 50x the observed noise).
constexpr double kMaxAbs = 1e-4;
constexpr double kMinCosine = 0.999999;
// The formats tower (golden README, "formats/"): width 32, 4 heads; its files do not say it.
constexpr int kFormatsHeads = 4;

torch::Tensor to_tensor(const TensorData& td) {
  if (td.dtype == stmc::io::DType::kI64) {
    auto v = td.to_i64();
    return torch::from_blob(v.data(), td.shape, torch::kInt64).clone();
  }
  auto v = td.to_f64();
  return torch::from_blob(v.data(), td.shape, torch::kFloat64).clone().to(torch::kFloat32);
}

struct RowStats {
  double max_abs = 0, min_cos = 1;
};

RowStats compare_rows(const torch::Tensor& got, const torch::Tensor& want) {
  RowStats s;
  const torch::Tensor g = got.to(torch::kFloat64), w = want.to(torch::kFloat64);
  s.max_abs = (g - w).abs().max().item<double>();
  const torch::Tensor cos = (g * w).sum(1) / (g.norm(2, 1) * w.norm(2, 1));
  s.min_cos = cos.min().item<double>();
  return s;
}

ClipTextTower tower_of(const ClipTextWeights& w) {
  return ClipTextTower(w.config, w.tensors, "");
}

std::vector<std::string> golden_files(const std::string& stem) {
  std::vector<std::string> out;
  const fs::path dir = stmc::test::golden_path("clip");
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(stem, 0) == 0 && e.path().extension() == ".safetensors") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

nlohmann::json formats_golden() {
  return nlohmann::json::parse(
      stmc::core::read_file(stmc::test::golden_path("clip/formats/golden.json")));
}

torch::Tensor json_matrix(const nlohmann::json& rows, torch::Dtype dtype) {
  const int64_t n = static_cast<int64_t>(rows.size()), d = static_cast<int64_t>(rows[0].size());
  torch::Tensor t = torch::empty({n, d}, torch::kFloat64);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < d; ++j) t[i][j] = rows[i][j].get<double>();
  return t.to(dtype);
}

}  // namespace

TEST(ClipTextTower, GoldenEncodeTextBothTowers) {
  const auto files = golden_files("encode_text");
  ASSERT_GE(files.size(), 2u) << "no clip/encode_text*.safetensors in " << stmc::test::golden_dir();
  for (const std::string& path : files) {
    const SafeTensors g = SafeTensors::load(path);
    const std::string weights =
        (fs::path(path).parent_path() / g.metadata().at("weights")).string();
    const ClipTextWeights w = read_clip_text_weights(weights);  // heads from its metadata
    const ClipTextTower tower = tower_of(w);
    const torch::Tensor tokens = to_tensor(g.get("tokens"));
    const torch::Tensor want = to_tensor(g.get("emb"));
    for (bool cut : {true, false}) {
      const torch::Tensor got = tower.encode_tokens(tokens, cut);
      ASSERT_EQ(got.sizes(), want.sizes());
      const RowStats s = compare_rows(got, want);
      const RowStats s64 = compare_rows(got, to_tensor(g.get("emb_f64")));
      EXPECT_LE(s.max_abs, kMaxAbs) << path;
      EXPECT_GE(s.min_cos, kMinCosine) << path;
      std::printf(
          "[ golden  ] %s (W%d H%d L%d E%d), %ld rows, %s: max|diff| %.2e (vs f64 %.2e), "
          "min cosine %.9f\n",
          fs::path(path).filename().c_str(), w.config.width, w.config.heads, w.config.layers,
          w.config.embed_dim, static_cast<long>(tokens.size(0)),
          cut ? "prefix cut" : "all 77 positions", s.max_abs, s64.max_abs, s.min_cos);
    }
    // One text at a time equals the batch (the batch's prefix is its longest text).
    for (int64_t i = 0; i < tokens.size(0); i += 17) {
      const torch::Tensor one = tower.encode_tokens(tokens.narrow(0, i, 1), true);
      EXPECT_LE(compare_rows(one, want.narrow(0, i, 1)).max_abs, kMaxAbs) << path << " row " << i;
    }
  }
}

TEST(ClipTextTower, GoldenIntermediates) {
  const auto files = golden_files("intermediates");
  ASSERT_FALSE(files.empty());
  for (const std::string& path : files) {
    const SafeTensors g = SafeTensors::load(path);
    const ClipTextWeights w = read_clip_text_weights(
        (fs::path(path).parent_path() / g.metadata().at("weights")).string());
    const ClipTextTower tower = tower_of(w);
    const torch::Tensor tokens = to_tensor(g.get("tokens"));
    stmc::model::ClipTrace trace;
    tower.encode_tokens(tokens, false, &trace);
    EXPECT_TRUE(torch::equal(tokens.argmax(1), to_tensor(g.get("eot_index"))));
    int checked = 0;
    for (const std::string& n : g.names()) {
      if (n == "tokens" || n == "eot_index") continue;
      ASSERT_TRUE(trace.count(n)) << "the tower does not trace " << n;
      const torch::Tensor want = to_tensor(g.get(n));
      const torch::Tensor got = trace.at(n);
      ASSERT_EQ(got.sizes(), want.sizes()) << n;
      // Relative to the tensor's scale: activations grow through the blocks (max |x| ~ 5).
      const double scale = std::max(1.0, want.abs().max().item<double>());
      const double err = (got - want).abs().max().item<double>();
      EXPECT_LE(err, 2e-5 * scale) << path << " " << n;
      std::printf("[ golden  ] %s %-22s max|diff| %.2e (max|x| %.2f)\n",
                  fs::path(path).filename().c_str(), n.c_str(), err, scale);
      ++checked;
    }
    EXPECT_GE(checked, 10);
  }
}

TEST(ClipWeights, ThreeFormsGiveTheGoldenEmbeddings) {
  const nlohmann::json g = formats_golden();
  torch::Tensor tokens =
      torch::empty({static_cast<int64_t>(g["tokens"].size()), 77}, torch::kInt64);
  for (size_t i = 0; i < g["tokens"].size(); ++i)
    for (int j = 0; j < 77; ++j)
      tokens[static_cast<int64_t>(i)][j] = g["tokens"][i][j].get<int64_t>();
  const torch::Tensor emb = json_matrix(g["emb"], torch::kFloat32);
  const torch::Tensor emb16 = json_matrix(g["emb_fp16_weights"], torch::kFloat32);
  const std::string dir = stmc::test::golden_path("clip/formats/");
  // A plain state dict .pt, written here from the OpenAI-named safetensors.
  const std::string sd_pt = stmc::test::temp_dir("clip_sd") + "/clip_state_dict.pt";
  stmc::io::write_torch_file(sd_pt, SafeTensors::load(dir + "clip_openai.safetensors"), {});
  struct Case {
    std::string path, form;
    const torch::Tensor* want;
  };
  for (const Case& c :
       {Case{dir + "clip_openai.safetensors", "safetensors-openai", &emb},
        Case{dir + "clip_hf.safetensors", "safetensors-hf", &emb}, Case{sd_pt, "state-dict", &emb},
        Case{dir + "clip_jit.pt", "torchscript", &emb16}}) {
    const ClipTextWeights w = read_clip_text_weights(c.path, kFormatsHeads);
    EXPECT_EQ(w.form, c.form) << c.path;
    EXPECT_EQ(w.config.width, 32);
    EXPECT_EQ(w.config.layers, 2);
    EXPECT_EQ(w.config.embed_dim, 16);
    const torch::Tensor got = tower_of(w).encode_tokens(tokens);
    const RowStats s = compare_rows(got, *c.want);
    EXPECT_LE(s.max_abs, kMaxAbs) << c.path;
    EXPECT_GE(s.min_cos, kMinCosine) << c.path;
    const double other = compare_rows(got, c.want == &emb ? emb16 : emb).max_abs;
    std::printf(
        "[ golden  ] %-26s %-18s vs %s max|diff| %.2e, min cosine %.9f (vs the other "
        "golden %.2e)\n",
        fs::path(c.path).filename().c_str(), w.form.c_str(),
        c.want == &emb ? "emb" : "emb_fp16_weights", s.max_abs, s.min_cos, other);
    if (c.form == "torchscript") {
      // The archive is fp16: its tensors stay F16, and it is not the fp32 golden.
      EXPECT_EQ(w.tensors.get("token_embedding.weight").dtype, stmc::io::DType::kF16);
      EXPECT_GT(other, 10 * kMaxAbs);
    }
  }
}

TEST(ClipWeights, HeadCountRules) {
  const std::string dir = stmc::test::golden_path("clip/formats/");
  // Width 32 says nothing about its heads: an error that asks for --clip-heads.
  EXPECT_NE(error_message_of([&] {
              read_clip_text_weights(dir + "clip_openai.safetensors");
            }).find("--clip-heads"),
            std::string::npos);
  // The traced archive states them in its MultiheadAttention code (CONSTANTS.c4 = 4).
  const ClipTextWeights jit = read_clip_text_weights(dir + "clip_jit.pt");
  EXPECT_EQ(jit.config.heads, 4);
  ASSERT_FALSE(jit.notes.empty());
  EXPECT_NE(jit.notes[0].find("TorchScript code"), std::string::npos) << jit.notes[0];
  EXPECT_NE(error_message_of([&] {
              read_clip_text_weights(dir + "clip_openai.safetensors", 5);
            }).find("do not divide"),
            std::string::npos);
  std::string why;
  EXPECT_EQ(stmc::model::resolve_clip_heads(512, std::nullopt, "", "x", why), 8);
  EXPECT_NE(why.find("/ 64"), std::string::npos);
  EXPECT_EQ(stmc::model::resolve_clip_heads(768, std::nullopt, "", "x", why), 12);
  // A Hugging Face config.json beside the weights gives it.
  const std::string hf = stmc::test::temp_dir("clip_hf_cfg");
  fs::copy_file(dir + "clip_hf.safetensors", hf + "/model.safetensors");
  stmc::core::write_file_atomic(hf + "/config.json",
                                R"({"text_config": {"num_attention_heads": 4}})");
  const ClipTextWeights w = read_clip_text_weights(hf + "/model.safetensors");
  EXPECT_EQ(w.config.heads, 4);
}

TEST(ClipWeights, CorruptedFilesNameTheTensor) {
  const std::string dir = stmc::test::golden_path("clip/formats/");
  const std::string tmp = stmc::test::temp_dir("clip_bad");
  const SafeTensors openai = SafeTensors::load(dir + "clip_openai.safetensors");
  const SafeTensors hf = SafeTensors::load(dir + "clip_hf.safetensors");
  auto without = [](const SafeTensors& in, const std::string& drop) {
    SafeTensors out;
    for (const auto& n : in.names())
      if (n != drop) out.add(n, in.get(n));
    return out;
  };
  auto reshaped = [](const SafeTensors& in, const std::string& name) {
    SafeTensors out;
    for (const auto& n : in.names()) {
      TensorData t = in.get(n);
      if (n == name) {  // same bytes, wrong shape
        t.shape = {1, t.numel()};
      }
      out.add(n, t);
    }
    return out;
  };
  struct Case {
    SafeTensors st;
    std::string file, expect;
  };
  const std::string c_fc = "transformer.resblocks.1.mlp.c_fc.bias";
  const std::string q = "text_model.encoder.layers.1.self_attn.q_proj.weight";
  const std::vector<Case> cases = {
      {without(openai, c_fc), "missing.safetensors", "missing tensor \"" + c_fc + "\""},
      {reshaped(openai, "transformer.resblocks.0.attn.in_proj_weight"), "shape.safetensors",
       "tensor \"transformer.resblocks.0.attn.in_proj_weight\" has shape [1, 3072]"},
      {without(openai, "text_projection"), "noproj.safetensors",
       "missing tensor \"text_projection\""},
      {without(hf, q), "hf_missing.safetensors", "missing tensor \"" + q + "\""},
      {without(hf, "text_projection.weight"), "hf_noproj.safetensors", "CLIPTextModel"},
      {reshaped(hf, "text_model.final_layer_norm.bias"), "hf_shape.safetensors",
       "tensor \"text_model.final_layer_norm.bias\" has shape"},
  };
  for (const Case& c : cases) {
    const std::string path = tmp + "/" + c.file;
    c.st.save(path);
    const std::string e = error_message_of([&] { read_clip_text_weights(path, kFormatsHeads); });
    EXPECT_NE(e.find(c.expect), std::string::npos) << e;
    EXPECT_NE(e.find(path), std::string::npos) << e;
  }
  // A state dict .pt missing a tensor, and a file that is no CLIP tower at all.
  const std::string pt = tmp + "/missing.pt";
  stmc::io::write_torch_file(pt, without(openai, c_fc), {});
  EXPECT_NE(error_message_of([&] { read_clip_text_weights(pt, kFormatsHeads); }).find(c_fc),
            std::string::npos);
  stmc::core::write_file_atomic(tmp + "/junk.safetensors", "not a safetensors file at all");
  EXPECT_EQ(stmc::test::error_code_of([&] { read_clip_text_weights(tmp + "/junk.safetensors"); }),
            stmc::ErrorCode::kFormat);
  EXPECT_NE(
      error_message_of([&] { read_clip_text_weights(tmp + "/none.pt"); }).find("no such file"),
      std::string::npos);
}

TEST(ClipWeights, LosslessF16Storage) {
  SafeTensors st;
  st.add("half_values", TensorData::from_f32({4}, {0.5f, -1.25f, 65504.0f, 5.9604645e-08f}));
  st.add("not_half", TensorData::from_f32({2}, {0.1f, 1.0f}));
  EXPECT_EQ(stmc::model::store_lossless_f16(st), 1);
  EXPECT_EQ(st.get("half_values").dtype, stmc::io::DType::kF16);
  EXPECT_EQ(st.get("half_values").to_f32(),
            (std::vector<float>{0.5f, -1.25f, 65504.0f, 5.9604645e-08f}));
  EXPECT_EQ(st.get("not_half").dtype, stmc::io::DType::kF32);
}
