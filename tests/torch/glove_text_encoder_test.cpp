// The GloVe-word text encoder of our own models (docs/training.md, "Using the exported model"),
// alone and through the engine with a tiny random glove-words model.
#include "model/glove_text_encoder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "stmc/engine.h"
#include "stmc/timeline.h"
#include "test_support.h"

using namespace stmc;

namespace {

constexpr int kDim = 8, kTokens = 6;

text::WordVectors vocab() {
  const std::vector<std::string> words = {"walk", "forward", "wave", "the", "right", "hand", "run"};
  std::vector<float> v;
  for (size_t w = 0; w < words.size(); ++w)
    for (int d = 0; d < kDim; ++d) v.push_back(static_cast<float>(w + 1) + 0.01f * d);
  return text::WordVectors(words, v, kDim);
}

std::string glove_model_path() {
  static const std::string path = [] {
    model::MdmConfig c;
    c.latent_dim = 32, c.num_layers = 1, c.num_heads = 4, c.ff_size = 48;
    c.tx_dim = kDim, c.n_text_tokens = kTokens;
    auto m = model::MdmModel::random(c, 5);
    model::ModelFile f = m->to_model_file();
    f.diffusion.timesteps = 10;
    f.text_encoder.kind = model::kGloveWordsKind;
    f.text_encoder.embedding = "test-vectors";
    f.text_encoder.dim = kDim;
    f.text_encoder.n_tokens = kTokens;
    vocab().add_to(&f.tensors, "text_vocab");
    const std::string p = test::temp_dir("glove_model") + "/glove.safetensors";
    f.save(p);
    return p;
  }();
  return path;
}

// The same model with a recommended CFG weight in its file ("sampling" metadata).
std::string guided_model_path() {
  static const std::string path = [] {
    model::ModelFile f = model::ModelFile::load(glove_model_path());
    f.sampling.guidance = 4.0;
    const std::string p = test::temp_dir("glove_model_guided") + "/guided.safetensors";
    f.save(p);
    return p;
  }();
  return path;
}

// The same model whose file names the hybrid sampler, switching at t = 5 of its 10 steps.
std::string hybrid_model_path() {
  static const std::string path = [] {
    model::ModelFile f = model::ModelFile::load(glove_model_path());
    f.sampling.sampler = "hybrid";
    f.sampling.switch_t = 6;
    const std::string p = test::temp_dir("glove_model_hybrid") + "/hybrid.safetensors";
    f.save(p);
    return p;
  }();
  return path;
}

// The same model whose file names the own crop context.
std::string own_context_model_path() {
  static const std::string path = [] {
    model::ModelFile f = model::ModelFile::load(glove_model_path());
    f.sampling.context = "own";
    const std::string p = test::temp_dir("glove_model_own") + "/own.safetensors";
    f.save(p);
    return p;
  }();
  return path;
}

}  // namespace

// The crop context: the model file's when none is asked for; own changes an arm-over-legs
// composition and leaves a one-prompt timeline (one crop driving every part) unchanged under
// DDIM; the command line names it; convert stamps it; a bad name is refused.
TEST(GloveTextEncoder, UnsetContextIsTheModelFilesContext) {
  Engine plain = Engine::load(glove_model_path());
  Engine own = Engine::load(own_context_model_path());
  EXPECT_EQ(plain.default_context(), CropContext::kShared);
  EXPECT_EQ(own.default_context(), CropContext::kOwn);
  const Timeline two =
      parse_timelines("walk forward # 0 # 3 # legs\nraise the left arm # 1 # 2 # left arm\n",
                      "t.txt")
          .at(0);
  GenerateOptions unset;
  unset.seed = 3;
  unset.sampler = SamplerKind::kDdim;
  GenerateOptions shared = unset, mine = unset;
  shared.context = CropContext::kShared;
  mine.context = CropContext::kOwn;
  const Motion a = own.generate(two, unset);
  EXPECT_EQ(a.joints, own.generate(two, mine).joints);
  EXPECT_EQ(a.joints, plain.generate(two, mine).joints);  // same weights
  EXPECT_NE(a.joints, own.generate(two, shared).joints);
  EXPECT_EQ(plain.generate(two, unset).joints, plain.generate(two, shared).joints);
  // SINC has no shared state: the context does not change it.
  GenerateOptions sinc_shared = shared, sinc_own = mine;
  sinc_shared.mode = sinc_own.mode = GenerationMode::kSinc;
  EXPECT_EQ(plain.generate(two, sinc_shared).joints, plain.generate(two, sinc_own).joints);
  EXPECT_EQ(parse_crop_context("own"), CropContext::kOwn);
  EXPECT_EQ(crop_context_name(CropContext::kShared), "shared");
  EXPECT_NE(test::error_message_of([] { parse_crop_context("mine"); }).find("shared or own"),
            std::string::npos);

  const std::string dir = test::temp_dir("own_context_cli");
  core::write_file_atomic(dir + "/t.txt", "walk forward # 0 # 2 # legs\n");
  const auto run = [&](const std::string& args) {
    const std::string cmd = test::stmc_binary() + " " + args + " > " + dir + "/out.txt 2>&1";
    const int rc = std::system(cmd.c_str());
    return std::make_pair(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, core::read_file(dir + "/out.txt"));
  };
  const std::string gen = "generate " + dir + "/t.txt -o " + dir + "/m.json -q --model ";
  auto [rc, out] = run(gen + own_context_model_path());
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("context own (the model's)"), std::string::npos) << out;
  std::tie(rc, out) = run(gen + own_context_model_path() + " --context shared");
  EXPECT_NE(out.find("context shared,"), std::string::npos) << out;
  std::tie(rc, out) = run(gen + glove_model_path() + " --context sideways");
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--context"), std::string::npos) << out;
  std::tie(rc, out) =
      run("convert " + glove_model_path() + " -o " + dir + "/stamped.safetensors --context own");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(model::ModelFile::load(dir + "/stamped.safetensors").sampling.context.value_or(""),
            "own");
}

TEST(GloveTextEncoder, WordsPaddedMaskedUnknownAndEmpty) {
  const model::GloveTextEncoder enc(vocab(), kTokens);
  const model::TextTokens t = enc.encode(
      {"Walk forward!", "", "wave the zorbly hand", "walk walk walk walk walk walk run"});
  ASSERT_EQ(t.tokens.sizes(), (std::vector<int64_t>{4, kTokens, kDim}));
  ASSERT_EQ(t.mask.sizes(), (std::vector<int64_t>{4, kTokens}));
  // Lower-cased, punctuation dropped: two tokens, "walk" (row 0 -> 1.0) and "forward" (2.0).
  EXPECT_EQ(t.mask[0].sum().item<int64_t>(), 2);
  EXPECT_FLOAT_EQ(t.tokens[0][0][0].item<float>(), 1.0f);
  EXPECT_FLOAT_EQ(t.tokens[0][1][3].item<float>(), 2.03f);
  EXPECT_EQ(t.tokens[0].slice(0, 2).abs().sum().item<float>(), 0.0f) << "padding is zero";
  // "" is the unconditional input: no token at all.
  EXPECT_EQ(t.mask[1].sum().item<int64_t>(), 0);
  EXPECT_EQ(t.tokens[1].abs().sum().item<float>(), 0.0f);
  // An unknown word keeps its place as a valid zero token.
  EXPECT_EQ(t.mask[2].sum().item<int64_t>(), 4);
  EXPECT_EQ(t.tokens[2][2].abs().sum().item<float>(), 0.0f);
  EXPECT_FLOAT_EQ(t.tokens[2][3][0].item<float>(), 6.0f);
  // Seven words: the first six are kept.
  EXPECT_EQ(t.mask[3].sum().item<int64_t>(), kTokens);
  EXPECT_FLOAT_EQ(t.tokens[3][5][0].item<float>(), 1.0f);
  const model::TextReport r = enc.report("wave the zorbly hand");
  ASSERT_EQ(r.unknown.size(), 1u);
  EXPECT_EQ(r.unknown[0], "zorbly");
  EXPECT_EQ(enc.report("walk walk walk walk walk walk run").dropped_words, 1);
  EXPECT_EQ(enc.report("walk").dropped_words, 0);
}

TEST(GloveTextEncoder, EngineGeneratesAnyTextAndWarns) {
  Engine engine = Engine::load(glove_model_path());
  const Timeline tl = parse_timelines(
                          "walk forward # 0 # 2 # legs\n"
                          "wave the zorbly hand # 0.5 # 1.5 # right arm\n",
                          "t.txt")
                          .at(0);
  const std::vector<std::string> w = engine.text_warnings(tl);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("zorbly"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("t.txt:2"), std::string::npos) << w[0];
  GenerateOptions o;
  o.seed = 2;
  const Motion a = engine.generate(tl, o);
  EXPECT_EQ(a.n_frames, 40);
  // The text conditions the motion: another text, another motion (same seed).
  const Timeline other = parse_timelines(
                             "run # 0 # 2 # legs\n"
                             "wave the zorbly hand # 0.5 # 1.5 # right arm\n",
                             "t.txt")
                             .at(0);
  EXPECT_NE(engine.generate(other, o).joints, a.joints);
  EXPECT_EQ(engine.generate(tl, o).joints, a.joints);
}

TEST(GloveTextEncoder, UnsetGuidanceIsTheModelFilesWeight) {
  const Timeline tl = parse_timelines("walk forward # 0 # 2 # legs\n", "t.txt").at(0);
  Engine plain = Engine::load(glove_model_path());
  Engine guided = Engine::load(guided_model_path());
  EXPECT_EQ(plain.default_guidance(), 2.5);
  EXPECT_EQ(guided.default_guidance(), 4.0);
  GenerateOptions unset;
  unset.seed = 3;
  GenerateOptions w4 = unset, w25 = unset;
  w4.guidance = 4.0;
  w25.guidance = 2.5;
  // Same weights, so only the guidance differs between the two files.
  const Motion a = guided.generate(tl, unset);
  EXPECT_EQ(a.joints, guided.generate(tl, w4).joints);
  EXPECT_EQ(a.joints, plain.generate(tl, w4).joints);
  EXPECT_NE(a.joints, guided.generate(tl, w25).joints);
  EXPECT_EQ(plain.generate(tl, unset).joints, plain.generate(tl, w25).joints);
  // The command line says which weight it used and whose it was.
  const std::string dir = test::temp_dir("guided_cli");
  core::write_file_atomic(dir + "/t.txt", "walk forward # 0 # 2 # legs\n");
  for (const std::string extra : {"", " --guidance 1.5"}) {
    const std::string cmd = test::stmc_binary() + " generate " + dir + "/t.txt -o " + dir +
                            "/m.json --model " + guided_model_path() + " -q" + extra + " > " + dir +
                            "/out.txt 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << core::read_file(dir + "/out.txt");
    const std::string out = core::read_file(dir + "/out.txt");
    const std::string want = extra.empty() ? "guidance 4 (the model's)" : "guidance 1.5,";
    EXPECT_NE(out.find(want), std::string::npos) << out;
  }
  const std::string bad = test::stmc_binary() + " generate " + dir + "/t.txt -o " + dir +
                          "/m.json --model " + guided_model_path() + " -q --guidance 80 > " + dir +
                          "/bad.txt 2>&1";
  const int rc = std::system(bad.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2) << core::read_file(dir + "/bad.txt");
  EXPECT_NE(core::read_file(dir + "/bad.txt").find("--guidance"), std::string::npos);
}

TEST(GloveTextEncoder, UnsetSamplerIsTheModelFilesSampler) {
  const Timeline tl = parse_timelines("walk forward # 0 # 2 # legs\n", "t.txt").at(0);
  Engine plain = Engine::load(glove_model_path());
  Engine hybrid = Engine::load(hybrid_model_path());
  EXPECT_EQ(plain.default_sampler(), SamplerKind::kDdpm);
  EXPECT_EQ(plain.default_switch_t(), 5);  // T / 2
  EXPECT_EQ(hybrid.default_sampler(), SamplerKind::kHybrid);
  EXPECT_EQ(hybrid.default_switch_t(), 6);
  GenerateOptions unset;
  unset.seed = 4;
  GenerateOptions h6 = unset, h3 = unset, ddpm = unset;
  h6.sampler = SamplerKind::kHybrid;
  h6.switch_t = 6;
  h3.sampler = SamplerKind::kHybrid;
  h3.switch_t = 3;
  ddpm.sampler = SamplerKind::kDdpm;
  const Motion a = hybrid.generate(tl, unset);
  EXPECT_EQ(a.joints, hybrid.generate(tl, h6).joints);
  EXPECT_EQ(a.joints, plain.generate(tl, h6).joints);  // same weights: only the sampler differs
  EXPECT_NE(a.joints, hybrid.generate(tl, h3).joints);
  EXPECT_NE(a.joints, hybrid.generate(tl, ddpm).joints);
  EXPECT_EQ(plain.generate(tl, unset).joints, plain.generate(tl, ddpm).joints);
  GenerateOptions bad = h6;
  bad.switch_t = 10;
  EXPECT_NE(test::error_message_of([&] { hybrid.generate(tl, bad); }).find("switch_t"),
            std::string::npos);
  // The command line says which sampler it used and whose it was; `convert` restamps a file.
  const std::string dir = test::temp_dir("hybrid_cli");
  core::write_file_atomic(dir + "/t.txt", "walk forward # 0 # 2 # legs\n");
  const auto run = [&](const std::string& args) {
    const std::string cmd = test::stmc_binary() + " " + args + " > " + dir + "/out.txt 2>&1";
    const int rc = std::system(cmd.c_str());
    return std::make_pair(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, core::read_file(dir + "/out.txt"));
  };
  const std::string gen = "generate " + dir + "/t.txt -o " + dir + "/m.json -q --model ";
  auto [rc, out] = run(gen + hybrid_model_path());
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("sampler hybrid (DDIM to t = 6) (the model's)"), std::string::npos) << out;
  std::tie(rc, out) = run(gen + hybrid_model_path() + " --sampler ddpm");
  EXPECT_NE(out.find("sampler ddpm,"), std::string::npos) << out;
  std::tie(rc, out) = run("convert " + glove_model_path() + " -o " + dir +
                          "/restamped.safetensors --sampler hybrid --switch-t 6 --guidance 3");
  ASSERT_EQ(rc, 0) << out;
  const model::ModelFile r = model::ModelFile::load(dir + "/restamped.safetensors");
  EXPECT_EQ(r.sampling.sampler.value_or(""), "hybrid");
  EXPECT_EQ(r.sampling.switch_t.value_or(0), 6);
  EXPECT_EQ(r.sampling.guidance.value_or(0), 3.0);
  EXPECT_EQ(r.tensors.get("text_vocab.vectors").bytes,
            model::ModelFile::load(glove_model_path()).tensors.get("text_vocab.vectors").bytes);
  std::tie(rc, out) =
      run("convert " + glove_model_path() + " -o " + dir + "/bad.safetensors --sampler euler");
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("unknown sampler 'euler'"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.safetensors"));
}

TEST(ProbeCli, TableAndJsonForSelectedProbes) {
  const std::string dir = test::temp_dir("probe_cli");
  const std::string cmd = test::stmc_binary() + " probe --model " + glove_model_path() +
                          " --only 'walk forward' --only bow --seeds 2 --sampler ddim --steps 3" +
                          " -q --json " + dir + "/p.json > " + dir + "/out.txt 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  // A random model fails the probes: exit 1 (0 would mean all passed), never 2 (bad input).
  EXPECT_EQ(WEXITSTATUS(rc), 1) << core::read_file(dir + "/out.txt");
  const std::string out = core::read_file(dir + "/out.txt");
  EXPECT_NE(out.find("| walk forward | forward speed (m/s) |"), std::string::npos) << out;
  EXPECT_NE(out.find("| bow | head drop (m) |"), std::string::npos) << out;
  EXPECT_NE(out.find("realism"), std::string::npos) << out;
  EXPECT_EQ(out.find("| wave"), std::string::npos) << "only the selected probes run";
  const auto j = nlohmann::json::parse(core::read_file(dir + "/p.json"));
  ASSERT_EQ(j.size(), 3u);  // two probes + realism
  EXPECT_EQ(j[0]["probe"], "walk forward");
  EXPECT_EQ(j[0]["samples"], 2);
  EXPECT_EQ(j[2]["samples"], 4) << "realism judges every generated motion";
  for (const auto& p : j)
    for (const auto& c : p["checks"]) EXPECT_TRUE(c["median"].is_number());
  // Bad input: exit 2, with a message.
  const int bad = std::system((test::stmc_binary() + " probe --model " + glove_model_path() +
                               " --only nosuchprobe -q > " + dir + "/bad.txt 2>&1")
                                  .c_str());
  EXPECT_EQ(WEXITSTATUS(bad), 2);
  EXPECT_NE(core::read_file(dir + "/bad.txt").find("matches no probe"), std::string::npos);
}
