// The libtorch MDM-SMPL denoiser against the reference (golden README §4): every config of
// denoiser_cases.json, weights from .safetensors and from the native .pt reader, output and
// every intermediate activation on the valid positions; the full-size architecture's names,
// shapes and parameter count; strict rejection of mismatched weights.
#include "model/mdm_denoiser.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "io/torch_checkpoint.h"
#include "stmc/error.h"
#include "test_support.h"

using stmc::io::SafeTensors;
using stmc::io::TensorData;
using stmc::model::MdmConfig;
using stmc::model::MdmModel;

namespace {

constexpr double kAtol = 1e-4;  // golden README §4

nlohmann::json read_json(const std::string& rel) {
  return nlohmann::json::parse(stmc::core::read_file(stmc::test::golden_path(rel)));
}

torch::Tensor tensor(const TensorData& td) {
  if (td.dtype == stmc::io::DType::kI64) {
    auto v = td.to_i64();
    return torch::from_blob(v.data(), td.shape, torch::kInt64).clone();
  }
  auto v = td.to_f32();
  return torch::from_blob(v.data(), td.shape, torch::kFloat32).clone();
}
torch::Tensor bool_tensor(const TensorData& td) {
  return tensor(td).to(torch::kBool);
}

MdmConfig config_of(const nlohmann::json& c) {
  MdmConfig m;
  m.nfeats = c["nfeats"];
  m.tx_dim = c["tx_dim"];
  m.latent_dim = c["latent_dim"];
  m.num_layers = c["num_layers"];
  m.num_heads = c["num_heads"];
  m.ff_size = c["ff_size"];
  m.nb_registers = c["nb_registers"];
  m.n_text_tokens = c["n_text_tokens"];
  m.activation = c["activation"];
  return m;
}

std::string file_with(const nlohmann::json& c, const std::string& suffix) {
  for (const auto& f : c["files"]) {
    const std::string s = f.get<std::string>();
    if (s.size() >= suffix.size() &&
        s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        (suffix == "_io.safetensors" || s.find("_io.") == std::string::npos))
      return stmc::test::golden_path(s);
  }
  ADD_FAILURE() << "no file *" << suffix;
  return "";
}

// max |a − b| over the positions where valid ([B, N] bool) is true; a, b [B, N, ...].
double max_err(const torch::Tensor& a, const torch::Tensor& b, const torch::Tensor& valid) {
  EXPECT_EQ(a.sizes(), b.sizes());
  if (a.sizes() != b.sizes()) return 1e30;
  torch::Tensor diff = (a - b).abs();
  torch::Tensor m = valid;
  while (m.dim() < diff.dim()) m = m.unsqueeze(-1);
  diff = diff * m.to(torch::kFloat32);
  return diff.max().item<double>();
}

struct GoldenCase {
  std::string name;
  MdmConfig config;
  SafeTensors io;
  stmc::sampler::DenoiserInput in;
};

GoldenCase load_case(const nlohmann::json& c) {
  GoldenCase g{c["name"], config_of(c), SafeTensors::load(file_with(c, "_io.safetensors")), {}};
  g.in.x = tensor(g.io.get("x"));
  g.in.mask = bool_tensor(g.io.get("mask"));
  g.in.t = tensor(g.io.get("t"));
  g.in.tx = tensor(g.io.get("tx"));
  g.in.tx_mask = bool_tensor(g.io.get("tx_mask"));
  return g;
}

void check_against_golden(MdmModel& model, const GoldenCase& g, const std::string& source) {
  stmc::model::MdmActivations act;
  const torch::Tensor out = model.forward_debug(g.in, &act);
  const torch::Tensor aug = bool_tensor(g.io.get("aug_mask"));
  const torch::Tensor all_b = torch::ones({g.in.x.size(0)}, torch::kBool);
  struct Item {
    std::string name;
    torch::Tensor ours, valid;
  };
  std::vector<Item> items = {{"output", out, g.in.mask},
                             {"debug.time_emb", act.time_emb, all_b},
                             {"debug.tx_emb", act.tx_emb, g.in.tx_mask},
                             {"debug.skel_emb", act.skel_emb, g.in.mask},
                             {"debug.xseq", act.xseq, aug}};
  for (size_t k = 0; k < act.layers.size(); ++k)
    items.push_back({"debug.layer" + std::to_string(k), act.layers[k], aug});
  // Every debug tensor of the golden file is compared (none left unchecked).
  size_t n_debug = 0;
  for (const auto& n : g.io.names()) n_debug += n.rfind("debug.", 0) == 0;
  EXPECT_EQ(n_debug + 1, items.size()) << "golden debug tensors vs ours";
  std::string report;
  for (const auto& it : items) {
    ASSERT_TRUE(g.io.has(it.name)) << it.name;
    const double e = max_err(it.ours, tensor(g.io.get(it.name)), it.valid);
    EXPECT_LE(e, kAtol) << g.name << " (" << source << ") " << it.name;
    char buf[64];
    std::snprintf(buf, sizeof buf, " %s=%.2e", it.name.c_str(), e);
    report += buf;
  }
  // forward() (the fast path where enabled) against the golden output too.
  const double e_fast = max_err(model.forward(g.in), tensor(g.io.get("output")), g.in.mask);
  EXPECT_LE(e_fast, kAtol) << g.name << " (" << source << ") forward()";
  std::printf("[ golden  ] denoiser %s from %s: max |err| on valid positions:%s forward()=%.2e\n",
              g.name.c_str(), source.c_str(), report.c_str(), e_fast);
}

}  // namespace

TEST(MdmDenoiser, MatchesGoldenForEveryConfig) {
  int n = 0;
  const auto cases = read_json("denoiser_cases.json");
  for (const auto& c : cases["configs"]) {
    const GoldenCase g = load_case(c);
    SCOPED_TRACE(g.name);
    auto from_st = MdmModel::from_state_dict(
        g.config, SafeTensors::load(file_with(c, ".safetensors")), g.name);
    EXPECT_EQ(from_st->n_parameters(), c["n_params"].get<int64_t>());
    check_against_golden(*from_st, g, "safetensors");
    auto from_pt = MdmModel::from_state_dict(
        g.config, stmc::io::read_torch_state_dict(file_with(c, ".pt")), g.name);
    check_against_golden(*from_pt, g, "pt");
    // The text normalizer reproduces the golden normalized tokens.
    const torch::Tensor tx = from_st->normalize_text(tensor(g.io.get("tx_raw")), g.in.tx_mask);
    EXPECT_LE((tx - g.in.tx).abs().max().item<double>(), kAtol);
    // Round trip of the normalizers.
    const torch::Tensor back = from_st->unnormalize_motion(from_st->normalize_motion(g.in.x));
    EXPECT_LE((back - g.in.x).abs().max().item<double>(), 1e-4);
    ++n;
  }
  EXPECT_GT(n, 0) << "denoiser_cases.json lists no config (denoiser_X.safetensors and "
                     "denoiser_X_io.safetensors would hold one)";
  std::printf("[ golden  ] %d denoiser configs checked (atol %.0e)\n", n, kAtol);
}

TEST(MdmDenoiser, PaddingDoesNotChangeValidOutputs) {
  // The same element alone and inside a padded batch with another element.
  MdmConfig c;
  c.latent_dim = 32, c.num_layers = 2, c.num_heads = 4, c.ff_size = 64, c.n_text_tokens = 2;
  auto m = MdmModel::random(c, 7);
  torch::manual_seed(3);
  stmc::sampler::DenoiserInput one{torch::randn({1, 9, 205}), torch::ones({1, 9}, torch::kBool),
                                   torch::tensor({42}, torch::kInt64), torch::randn({1, 2, 512}),
                                   torch::tensor({{true, false}})};
  one.tx.select(1, 1).zero_();
  const torch::Tensor y1 = m->forward(one);
  stmc::sampler::DenoiserInput two{torch::zeros({2, 15, 205}), torch::zeros({2, 15}, torch::kBool),
                                   torch::tensor({5, 42}, torch::kInt64), torch::randn({2, 2, 512}),
                                   torch::tensor({{true, true}, {true, false}})};
  two.x[1].narrow(0, 0, 9).copy_(one.x[0]);
  two.mask[1].narrow(0, 0, 9).fill_(true);
  two.mask[0].fill_(true);
  two.x[0].normal_();
  two.tx[1].copy_(one.tx[0]);
  const torch::Tensor y2 = m->forward(two);
  EXPECT_LE((y2[1].narrow(0, 0, 9) - y1[0]).abs().max().item<double>(), 1e-5);
}

TEST(MdmDenoiser, BlasAttentionEqualsTorchAttention) {
  // The in-place BLAS attention against torch's bmm path, on a batch whose attention groups
  // are consecutive (rows 0-1), not consecutive (rows 2 and 4) and single (row 3), with masked
  // text tokens and padded frames.
  if (!stmc::model::blas_attention_available()) GTEST_SKIP() << "no sgemm_ in this process";
  MdmConfig c;
  c.latent_dim = 48, c.num_layers = 2, c.num_heads = 4, c.ff_size = 96, c.n_text_tokens = 3;
  auto m = MdmModel::random(c, 11);
  torch::manual_seed(5);
  const int64_t b = 5, l = 20;
  const std::vector<int64_t> frames = {20, 20, 13, 7, 13};
  stmc::sampler::DenoiserInput in{torch::randn({b, l, 205}), torch::zeros({b, l}, torch::kBool),
                                  torch::tensor({3, 50, 99, 0, 12}, torch::kInt64),
                                  torch::randn({b, 3, 512}), torch::ones({b, 3}, torch::kBool)};
  for (int64_t i = 0; i < b; ++i) in.mask[i].narrow(0, 0, frames[i]).fill_(true);
  in.tx_mask[3].narrow(0, 1, 2).fill_(false);
  const bool fast = stmc::model::fast_path_enabled();
  stmc::model::set_fast_path(false);  // both on the torch path (mdm_fast_test.cpp: the fast one)
  stmc::model::set_blas_attention(false);
  const torch::Tensor ref = m->forward(in);
  stmc::model::set_blas_attention(true);
  const torch::Tensor out = m->forward(in);
  stmc::model::set_fast_path(fast);
  const double err = (out - ref).abs().max().item<double>();
  std::printf("[ denoise ] BLAS attention vs torch bmm: max |diff| %.2e\n", err);
  EXPECT_LE(err, 1e-5);
  EXPECT_GT(ref.abs().max().item<double>(), 0.1);
}

TEST(MdmDenoiser, FullSizeArchitectureHasReferenceKeys) {
  const auto j = read_json("full_model_keys.json");
  const MdmConfig c = MdmConfig::from_json(j["config"], "full_model_keys.json");
  auto m = MdmModel::random(c, 1);
  EXPECT_EQ(m->n_parameters(), j["n_params"].get<int64_t>());
  const SafeTensors sd = m->state_dict();
  ASSERT_EQ(sd.names().size(), j["keys"].size());
  EXPECT_EQ(static_cast<int>(sd.names().size()), j["n_state_dict_keys"].get<int>());
  for (size_t i = 0; i < sd.names().size(); ++i) {
    EXPECT_EQ(sd.names()[i], j["keys"][i][0].get<std::string>()) << "key " << i;
    EXPECT_EQ(sd.get(sd.names()[i]).shape, j["keys"][i][1].get<std::vector<int64_t>>())
        << sd.names()[i];
  }
  std::printf("[ golden  ] full-size architecture: %zu keys, %lld parameters\n", sd.names().size(),
              static_cast<long long>(m->n_parameters()));
}

TEST(MdmDenoiser, RejectsMismatchedWeightsByName) {
  const auto c = read_json("denoiser_cases.json")["configs"][0];
  const MdmConfig config = config_of(c);
  const SafeTensors good = SafeTensors::load(file_with(c, ".safetensors"));
  auto message = [&](const SafeTensors& st) {
    try {
      MdmModel::from_state_dict(config, st, "w.safetensors");
    } catch (const stmc::Error& e) {
      EXPECT_EQ(e.code(), stmc::ErrorCode::kFormat);
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  auto copy_except = [&](const std::string& skip) {
    SafeTensors st;
    for (const auto& n : good.names())
      if (n != skip) st.add(n, good.get(n));
    return st;
  };
  const std::string victim = "denoiser.seqTransEncoder.layers.1.linear1.weight";
  const auto shape = stmc::model::shape_string(good.get(victim).shape);
  std::string m = message(copy_except(victim));
  EXPECT_NE(m.find("missing tensor \"" + victim + "\" " + shape), std::string::npos) << m;
  SafeTensors extra = copy_except("");
  extra.add("denoiser.extra.weight", TensorData::from_f32({2}, {1, 2}));
  m = message(extra);
  EXPECT_NE(m.find("unexpected tensor \"denoiser.extra.weight\" [2]"), std::string::npos) << m;
  SafeTensors bad = copy_except(victim);
  bad.add(victim, TensorData::from_f32({3, 2}, {1, 2, 3, 4, 5, 6}));
  m = message(bad);
  EXPECT_NE(
      m.find("tensor \"" + victim + "\" has shape [3, 2] but the architecture needs " + shape),
      std::string::npos)
      << m;
  EXPECT_NE(m.find("w.safetensors"), std::string::npos);
  // The wrong architecture for good weights: every layer's tensors are named.
  MdmConfig wider = config;
  wider.num_layers += 1;
  try {
    MdmModel::from_state_dict(wider, good, "w");
    FAIL();
  } catch (const stmc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing tensor \"denoiser.seqTransEncoder.layers." +
                                         std::to_string(config.num_layers)),
              std::string::npos)
        << e.what();
  }
}

TEST(MdmDenoiser, RejectsBadInputs) {
  MdmConfig c;
  c.latent_dim = 16, c.num_layers = 1, c.num_heads = 2, c.ff_size = 16;
  auto m = MdmModel::random(c, 1);
  stmc::sampler::DenoiserInput in{torch::zeros({1, 4, 205}), torch::ones({1, 4}, torch::kBool),
                                  torch::tensor({3}, torch::kInt64), torch::zeros({1, 1, 512}),
                                  torch::ones({1, 1}, torch::kBool)};
  EXPECT_NO_THROW(m->forward(in));
  auto bad = in;
  bad.x = torch::zeros({1, 4, 204});
  EXPECT_THROW(m->forward(bad), stmc::Error);
  bad = in;
  bad.t = torch::tensor({5000}, torch::kInt64);
  EXPECT_THROW(m->forward(bad), stmc::Error);
  bad = in;
  bad.mask = torch::ones({1, 4}, torch::kFloat32);
  EXPECT_THROW(m->forward(bad), stmc::Error);
}
