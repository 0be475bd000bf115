// Our model file (save -> load round trip, strict validation), the precomputed text-embedding
// table and encoder, and `stmc convert` on a fixture of the reference's run-folder layout built
// from the golden denoiser files.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/torch_checkpoint.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "model/reference_converter.h"
#include "model/text_encoder.h"
#include "stmc/error.h"
#include "test_support.h"

namespace fs = std::filesystem;
using stmc::io::SafeTensors;
using stmc::io::TensorData;
using stmc::model::MdmConfig;
using stmc::model::MdmModel;
using stmc::model::ModelFile;
using stmc::model::TextTable;
using stmc::test::error_message_of;

namespace {

MdmConfig small_config() {
  MdmConfig c;
  c.latent_dim = 32, c.num_layers = 2, c.num_heads = 4, c.ff_size = 48, c.n_text_tokens = 2;
  return c;
}

stmc::sampler::DenoiserInput random_input(int64_t b, int64_t l, int64_t k) {
  torch::manual_seed(11);
  stmc::sampler::DenoiserInput in{torch::randn({b, l, 205}), torch::ones({b, l}, torch::kBool),
                                  torch::randint(0, 100, {b}, torch::kInt64),
                                  torch::randn({b, k, 512}), torch::ones({b, k}, torch::kBool)};
  return in;
}

torch::Tensor to_tensor(const TensorData& td) {
  if (td.dtype == stmc::io::DType::kI64) {
    auto v = td.to_i64();
    return torch::from_blob(v.data(), td.shape, torch::kInt64).clone();
  }
  auto v = td.to_f32();
  return torch::from_blob(v.data(), td.shape, torch::kFloat32).clone();
}

nlohmann::json first_denoiser_case() {
  return nlohmann::json::parse(
      stmc::core::read_file(stmc::test::golden_path("denoiser_cases.json")))["configs"][0];
}

// The reference run folder layout (spec §8) from a golden denoiser case.
std::string make_run_folder(const nlohmann::json& c, const std::string& name,
                            bool normalizers_in_ckpt) {
  const std::string dir = stmc::test::temp_dir(name);
  const SafeTensors st = SafeTensors::load(stmc::test::golden_path(
      std::string("denoiser_") + c["name"].get<std::string>() + ".safetensors"));
  SafeTensors ckpt;
  for (const auto& n : st.names())
    if (normalizers_in_ckpt || n.find("_normalizer.") == std::string::npos) ckpt.add(n, st.get(n));
  fs::create_directories(dir + "/logs/checkpoints");
  stmc::io::TorchWriteOptions o;
  o.layout = stmc::io::TorchLayout::kLightning;
  o.root = "last";
  stmc::io::write_torch_file(dir + "/logs/checkpoints/last.ckpt", ckpt, o);
  o.layout = stmc::io::TorchLayout::kTensor;
  for (const char* which : {"motion", "text"})
    for (const char* stat : {"mean", "std"}) {
      SafeTensors one;
      one.add("x", st.get(std::string(which) + "_normalizer." + stat));
      fs::create_directories(dir + "/" + which + "_stats");
      o.root = stat;
      stmc::io::write_torch_file(dir + "/" + which + "_stats/" + stat + ".pt", one, o);
    }
  // The resolved hydra config's relevant parts, as the reference saves them.
  nlohmann::json den = {{"_target_", "src.model.mdm_smpl.TransformerDenoiser"}};
  for (const char* k : {"nfeats", "tx_dim", "latent_dim", "ff_size", "num_layers", "num_heads",
                        "dropout", "nb_registers", "activation"})
    den[k] = c[k];
  const nlohmann::json cfg = {
      {"diffusion",
       {{"_target_", "src.model.gaussian.GaussianDiffusion"},
        {"denoiser", den},
        {"timesteps", 100},
        {"prediction", "x"},
        {"lr", 1e-4},
        {"schedule",
         {{"_target_", "src.model.schedule.cosine.CosineBetaSchedule"}, {"s", 0.008}}}}},
      {"data", {{"motion_loader", {{"fps", 20.0}, {"nfeats", 205}}}}},
      {"text_encoder", {{"modelname", "ViT-B/32"}, {"mean_pooling", false}}}};
  stmc::core::write_file_atomic(dir + "/config.json", cfg.dump(2));
  return dir;
}

// The model's output on the golden io inputs vs the golden output (valid frames).
double golden_output_error(MdmModel& m, const nlohmann::json& c) {
  const SafeTensors io = SafeTensors::load(
      stmc::test::golden_path("denoiser_" + c["name"].get<std::string>() + "_io.safetensors"));
  stmc::sampler::DenoiserInput in{
      to_tensor(io.get("x")), to_tensor(io.get("mask")).to(torch::kBool), to_tensor(io.get("t")),
      torch::Tensor(), to_tensor(io.get("tx_mask")).to(torch::kBool)};
  in.tx = m.normalize_text(to_tensor(io.get("tx_raw")), in.tx_mask);
  const torch::Tensor y = m.forward(in);
  const torch::Tensor want = to_tensor(io.get("output"));
  return ((y - want).abs() * in.mask.unsqueeze(-1).to(torch::kFloat32)).max().item<double>();
}

}  // namespace

TEST(ModelFile, SaveLoadRoundTrip) {
  auto m = MdmModel::random(small_config(), 5);
  ModelFile f = m->to_model_file();
  f.source = "unit test";
  f.features.fps = 30;
  f.text_table = TextTable::load(stmc::test::golden_path("text_embeddings.safetensors"));
  const std::string path = stmc::test::temp_dir("model_rt") + "/m.safetensors";
  f.save(path);
  const ModelFile g = ModelFile::load(path);
  EXPECT_TRUE(g.architecture == f.architecture);
  EXPECT_EQ(g.features.fps, 30);
  EXPECT_EQ(g.source, "unit test");
  EXPECT_EQ(g.text_encoder.embedding, "clip-vit-b32");
  ASSERT_TRUE(g.text_table);
  EXPECT_EQ(g.text_table->texts(), f.text_table->texts());
  auto m2 = MdmModel::from_model_file(g, path);
  const SafeTensors a = m->state_dict(), b = m2->state_dict();
  ASSERT_EQ(a.names(), b.names());
  for (const auto& n : a.names()) EXPECT_TRUE(a.get(n).bytes == b.get(n).bytes) << n;
  const auto in = random_input(2, 7, 2);
  EXPECT_TRUE(torch::equal(m->forward(in), m2->forward(in)));
}

TEST(ModelFile, RejectsInconsistentFiles) {
  auto m = MdmModel::random(small_config(), 5);
  SafeTensors st = m->to_model_file().to_safetensors();
  // Not our format.
  SafeTensors plain;
  for (const auto& n : st.names()) plain.add(n, st.get(n));
  EXPECT_NE(
      error_message_of([&] { ModelFile::parse(plain, "p.safetensors"); }).find("stmc convert"),
      std::string::npos);
  // A tensor of the wrong shape is named with both shapes.
  SafeTensors bad;
  for (const auto& [k, v] : st.metadata()) bad.set_metadata(k, v);
  for (const auto& n : st.names())
    bad.add(n,
            n == "denoiser.to_skel_layer.bias" ? TensorData::from_f32({3}, {1, 2, 3}) : st.get(n));
  const std::string e = error_message_of([&] { ModelFile::parse(bad, "b.safetensors"); });
  EXPECT_NE(e.find("\"denoiser.to_skel_layer.bias\" has shape [3] but the architecture needs "
                   "[205]"),
            std::string::npos)
      << e;
  // Metadata sections disagreeing with each other.
  SafeTensors feat = st;
  feat.set_metadata("features", R"({"layout":"smplrifke","nfeats":263,"fps":20})");
  EXPECT_NE(error_message_of([&] { ModelFile::parse(feat, "f"); }).find("features.nfeats"),
            std::string::npos);
  SafeTensors ver = st;
  ver.set_metadata("format_version", "99");
  EXPECT_NE(error_message_of([&] { ModelFile::parse(ver, "v"); }).find("version 99"),
            std::string::npos);
  SafeTensors arch = st;
  arch.set_metadata("architecture", R"({"latent_dim": 32, "bogus": 1})");
  EXPECT_NE(error_message_of([&] { ModelFile::parse(arch, "a"); }).find("bogus"),
            std::string::npos);
}

TEST(ModelFile, SamplingGuidanceIsOptionalAndChecked) {
  auto m = MdmModel::random(small_config(), 5);
  ModelFile f = m->to_model_file();
  // Without the metadata: the reference's weight, and no "sampling" key is written.
  EXPECT_FALSE(f.sampling.guidance);
  EXPECT_EQ(f.default_guidance(), 2.5);
  EXPECT_EQ(f.to_safetensors().metadata().count("sampling"), 0u);
  f.sampling.guidance = 3.25;
  const std::string path = stmc::test::temp_dir("model_sampling") + "/m.safetensors";
  f.save(path);
  const ModelFile g = ModelFile::load(path);
  ASSERT_TRUE(g.sampling.guidance);
  EXPECT_EQ(*g.sampling.guidance, 3.25);
  EXPECT_EQ(g.default_guidance(), 3.25);
  // Bad values and fields are named.
  const SafeTensors st = g.to_safetensors();
  auto with = [&](const std::string& v) {
    SafeTensors x = st;
    x.set_metadata("sampling", v);
    return error_message_of([&] { ModelFile::parse(x, "s.safetensors"); });
  };
  EXPECT_NE(with(R"({"guidance": -1})").find("sampling.guidance must be a number in 0..50"),
            std::string::npos);
  EXPECT_NE(with(R"({"guidance": 99})").find("sampling.guidance"), std::string::npos);
  EXPECT_NE(with(R"({"guidance": "high"})").find("\"guidance\" must be a number"),
            std::string::npos);
  EXPECT_NE(with(R"({"guidance": 3, "steps": 50})").find("unknown field \"steps\""),
            std::string::npos);
  EXPECT_NE(with(R"([3])").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(with(R"({"sampler": "euler"})").find("sampling.sampler \"euler\" is not a sampler"),
            std::string::npos);
  EXPECT_NE(with(R"({"sampler": 3})").find("\"sampler\" must be a string"), std::string::npos);
  EXPECT_NE(with(R"({"sampler": "hybrid", "switch_t": 0})").find("sampling.switch_t must be in"),
            std::string::npos);
  EXPECT_NE(with(R"({"switch_t": 1.5})").find("\"switch_t\" must be an integer"),
            std::string::npos);
  EXPECT_NE(with(R"({"context": "mine"})").find("sampling.context \"mine\" is not a crop context"),
            std::string::npos);
  EXPECT_NE(with(R"({"context": 1})").find("\"context\" must be a string"), std::string::npos);
  // The sampler, its switch step and the crop context round-trip.
  ModelFile h = g;
  h.sampling.sampler = "hybrid";
  h.sampling.switch_t = 40;
  h.sampling.context = "own";
  h.save(path);
  const ModelFile k = ModelFile::load(path);
  EXPECT_EQ(k.sampling.sampler.value_or(""), "hybrid");
  EXPECT_EQ(k.sampling.switch_t.value_or(0), 40);
  EXPECT_EQ(k.sampling.context.value_or(""), "own");
  EXPECT_EQ(k.sampling.guidance.value_or(0), 3.25);
  EXPECT_NE(with("{").find("metadata \"sampling\" is not valid JSON"), std::string::npos);
}

TEST(TextTable, GoldenTableLookups) {
  const std::string path = stmc::test::golden_path("text_embeddings.safetensors");
  const TextTable t = TextTable::load(path);
  const auto texts = nlohmann::json::parse(
      stmc::core::read_file(stmc::test::golden_path("text_embeddings.json")))["texts"];
  const auto emb = SafeTensors::load(path).get("emb").to_f32();
  ASSERT_EQ(t.size(), static_cast<int64_t>(texts.size()));
  EXPECT_TRUE(t.contains(""));
  stmc::model::TableTextEncoder enc(t);
  std::vector<std::string> all = texts.get<std::vector<std::string>>();
  std::reverse(all.begin(), all.end());
  const auto tok = enc.encode(all);
  ASSERT_EQ(tok.tokens.sizes(), (std::vector<int64_t>{t.size(), 1, 512}));
  EXPECT_TRUE(tok.mask.all().item<bool>());
  for (int64_t i = 0; i < t.size(); ++i) {
    const int64_t row = t.size() - 1 - i;  // reversed order
    const float* want = emb.data() + row * 512;
    EXPECT_EQ(std::memcmp(tok.tokens[i].data_ptr<float>(), want, 512 * sizeof(float)), 0) << i;
  }
  std::printf("[ golden  ] %lld table texts looked up\n", static_cast<long long>(t.size()));
  const std::string e = error_message_of([&] { enc.encode({"", "dance the tango"}); });
  EXPECT_NE(e.find("\"dance the tango\""), std::string::npos) << e;
  EXPECT_NE(e.find(path), std::string::npos) << e;
}

TEST(TextTable, MultiTokenRowsAndBadTables) {
  // 3 texts, up to 2 tokens of width 2.
  TextTable t({"", "a", "b"}, {1, 1, 9, 9, 2, 2, 3, 3, 4, 4, 0, 0}, 2, 2, {1, 2, 1}, "mem");
  stmc::model::TableTextEncoder enc(t);
  auto tok = enc.encode({"b", ""});
  EXPECT_EQ(tok.tokens.size(1), 1);  // K = the longest requested
  tok = enc.encode({"a", "b"});
  ASSERT_EQ(tok.tokens.sizes(), (std::vector<int64_t>{2, 2, 2}));
  EXPECT_TRUE(torch::equal(tok.mask, torch::tensor({{true, true}, {true, false}})));
  EXPECT_EQ(tok.tokens[0][1][0].item<float>(), 3);
  EXPECT_EQ(tok.tokens[1][1][0].item<float>(), 0);  // padded token zero
  EXPECT_EQ(TextTable({"", "x"}, {9, 9, 9, 9, 1, 2, 3, 4}, 2, 2, {1, 2}, "m").row_data(0)[2], 0);
  EXPECT_NE(error_message_of([] {
              TextTable({"a", "a"}, {1, 2}, 1, 1, {}, "dup");
            }).find("twice"),
            std::string::npos);
  EXPECT_NE(error_message_of([] {
              TextTable({"a", "b"}, {1}, 1, 1, {}, "rows");
            }).find("same order"),
            std::string::npos);
  // The texts file is required beside the tensors.
  const std::string dir = stmc::test::temp_dir("table");
  SafeTensors st;
  st.add("emb", TensorData::from_f32({1, 2}, {1, 2}));
  st.save(dir + "/t.safetensors");
  EXPECT_NE(error_message_of([&] { TextTable::load(dir + "/t.safetensors"); }).find("t.json"),
            std::string::npos);
  stmc::core::write_file_atomic(dir + "/t.json", R"([""])");
  EXPECT_EQ(TextTable::load(dir + "/t.safetensors").size(), 1);
}

TEST(Convert, ReferenceRunFolderToModelFile) {
  const auto c = first_denoiser_case();
  for (bool in_ckpt : {true, false}) {
    const std::string run = make_run_folder(c, in_ckpt ? "run_a" : "run_b", in_ckpt);
    stmc::model::ConvertOptions o;
    o.input = run;
    o.text_table = stmc::test::golden_path("text_embeddings.safetensors");
    const auto r = stmc::model::convert_reference(o);
    EXPECT_EQ(r.model.architecture.latent_dim, c["latent_dim"].get<int>());
    EXPECT_EQ(r.model.architecture.num_heads, c["num_heads"].get<int>());
    EXPECT_EQ(r.model.text_encoder.embedding, "clip-vit-b32");
    EXPECT_EQ(r.notes.empty(), in_ckpt);  // stats taken from the stats folder are reported
    const std::string out = run + "/model.safetensors";
    r.model.save(out);
    auto m = MdmModel::from_model_file(ModelFile::load(out), out);
    const double err = golden_output_error(*m, c);
    EXPECT_LE(err, 1e-4);
    std::printf("[ golden  ] converted run folder (normalizers %s): output max |err| %.2e\n",
                in_ckpt ? "in ckpt" : "from stats", err);
  }
}

TEST(Convert, PlainStateDictWithAndWithoutConfig) {
  const auto c = first_denoiser_case();
  const std::string run = make_run_folder(c, "run_c", true);
  stmc::model::ConvertOptions o;
  o.input = stmc::test::golden_path("denoiser_" + c["name"].get<std::string>() + ".pt");
  o.config = run + "/config.json";
  auto r = stmc::model::convert_reference(o);
  auto m = MdmModel::from_model_file(r.model, "pt");
  EXPECT_LE(golden_output_error(*m, c), 1e-4);
  // Without a config the head count is unknown for a non-released width: rejected, naming it.
  o.config.clear();
  ASSERT_NE(c["latent_dim"].get<int>(), 512);
  try {
    stmc::model::convert_reference(o);
    ADD_FAILURE() << "a bare state dict of width " << c["latent_dim"] << " was accepted";
  } catch (const stmc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--config"), std::string::npos) << e.what();
  }
}

TEST(Convert, BareReleasedWidthStateDictInfersTheArchitecture) {
  // A full-size (512/8/8/2048) random model saved as a bare state dict converts without a
  // config: every size but the head count comes from the shapes, and 8 heads is the release's.
  stmc::model::MdmConfig cfg;  // defaults: the released architecture
  cfg.num_layers = 1;          // keep the file small; the layer count is inferred anyway
  auto m = MdmModel::random(cfg, 3);
  const std::string dir = stmc::test::temp_dir("convert_bare512");
  auto mf = m->to_model_file();
  mf.save(dir + "/m.safetensors");
  stmc::model::ConvertOptions o;
  o.input = dir + "/m.safetensors";
  const auto r = stmc::model::convert_reference(o);
  EXPECT_EQ(r.model.architecture.latent_dim, 512);
  EXPECT_EQ(r.model.architecture.num_layers, 1);
  EXPECT_EQ(r.model.architecture.num_heads, 8);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes.back().find("num_heads"), std::string::npos);
}

TEST(Convert, CommandLine) {
  const auto c = first_denoiser_case();
  const std::string run = make_run_folder(c, "run_cli", true);
  const std::string bin = stmc::test::stmc_binary();
  const std::string out = run + "/cli.safetensors";
  int rc =
      std::system((bin + " convert " + run + " -o " + out + " > " + run + "/log 2>&1").c_str());
  EXPECT_EQ(rc, 0) << stmc::core::read_file(run + "/log");
  EXPECT_NO_THROW(ModelFile::load(out));
  // A broken run folder: exit 2 and no output file.
  fs::remove(run + "/logs/checkpoints/last.ckpt");
  const std::string out2 = run + "/cli2.safetensors";
  rc = std::system((bin + " convert " + run + " -o " + out2 + " > " + run + "/log2 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  EXPECT_FALSE(fs::exists(out2));
  EXPECT_NE(stmc::core::read_file(run + "/log2").find("last.ckpt"), std::string::npos);
}
