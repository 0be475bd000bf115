// The tiny benchmark of the eval tests (eval_run_test, distributed_test): a dataset folder of
// three synthetic test clips, a random generator with an embedded text table, a random
// evaluator, and a manifest over two timelines, written once per test process.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/file_util.h"
#include "eval/benchmark.h"
#include "evaluator/evaluator_file.h"
#include "io/safetensors.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "motion/smplrifke.h"
#include "motion/synthetic_motion.h"
#include "stmc/timeline.h"
#include "test_support.h"
#include "text/word_vectors.h"

namespace stmc::test {

inline const char* kTimelines =
    "walk in a circle # 0.0 # 3.0 # legs\n"
    "wave the right hand # 3.0 # 5.0 # right arm\n"
    "raise the left arm # 1.0 # 2.5 # left arm\n"
    "\n"
    "wave the right hand # 0.0 # 2.0 # right arm\n"
    "walk in a circle # 2.0 # 4.0 # legs\n"
    "jump # 0.5 # 1.5 # head\n";  // "jump" is not a covered text

struct EvalFixture {
  std::string dir, model, evaluator, manifest, data;
};

// A tiny dataset folder: three test clips (synthetic walk / wave motions), stats, index.
inline void write_eval_dataset(const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::vector<float> feats;
  nlohmann::json clips = nlohmann::json::array();
  const std::vector<std::pair<std::string, std::string>> src = {
      {"walk", "walk_turn (left)"}, {"wave", "wave (right)"}, {"walk", "raise (left)"}};
  int64_t offset = 0;
  for (size_t i = 0; i < src.size(); ++i) {
    const int n = 60 + 10 * static_cast<int>(i);
    const std::vector<double> f =
        motion::smplrifke::encode(motion::make_synthetic_motion(src[i].first, n));
    feats.insert(feats.end(), f.begin(), f.end());
    clips.push_back({{"id", "c" + std::to_string(i)},
                     {"split", "test"},
                     {"mirrored", false},
                     {"offset", offset},
                     {"n_frames", n},
                     {"actions", nlohmann::json::array({src[i].second})},
                     {"captions", nlohmann::json::array({{{"text", "x"}, {"parts", {"legs"}}}})}});
    offset += n;
  }
  io::SafeTensors fs;
  fs.add("features", io::TensorData::from_f32({offset, 205}, feats));
  fs.save(dir + "/features.safetensors");
  io::SafeTensors st;
  st.add("mean", io::TensorData::from_f64({205}, std::vector<double>(205, 0.0)));
  st.add("std", io::TensorData::from_f64({205}, std::vector<double>(205, 1.0)));
  st.save(dir + "/stats.safetensors");
  core::write_file_atomic(dir + "/index.json",
                          nlohmann::json({{"clips", clips}, {"n_frames", offset}}).dump());
}

inline const EvalFixture& eval_fixture() {
  static const EvalFixture f = [] {
    EvalFixture x;
    x.dir = test::temp_dir("eval_run");
    x.data = x.dir + "/data";
    write_eval_dataset(x.data);
    // Generator: latent 32, 10 steps, an embedded table of every text the methods use.
    model::MdmConfig c;
    c.latent_dim = 32, c.num_layers = 1, c.num_heads = 4, c.ff_size = 48, c.n_text_tokens = 1;
    auto m = model::MdmModel::random(c, 3);
    model::ModelFile mf = m->to_model_file();
    mf.diffusion.timesteps = 10;
    std::vector<std::string> texts = {""};
    for (const Timeline& tl : parse_timelines(kTimelines, "t.txt")) {
      for (const auto& iv : tl.intervals) texts.push_back(iv.text);
      for (const auto& iv : make_onetext(tl).intervals) texts.push_back(iv.text);
      for (const auto& iv : make_singletrack(tl).intervals) texts.push_back(iv.text);
    }
    std::sort(texts.begin(), texts.end());
    texts.erase(std::unique(texts.begin(), texts.end()), texts.end());
    std::vector<float> emb;
    for (size_t i = 0; i < texts.size(); ++i)
      for (int d = 0; d < c.tx_dim; ++d) emb.push_back(std::sin(0.1f * d + i));
    mf.text_table = model::TextTable(texts, emb, 1, c.tx_dim, {}, "tiny");
    x.model = x.dir + "/gen.safetensors";
    mf.save(x.model);
    // Evaluator: random weights, a 6-word vocabulary.
    evaluator::EvaluatorFile ef;
    ef.config.latent = 16, ef.config.heads = 2, ef.config.ff = 16, ef.config.embed = 8;
    ef.config.word_dim = 4;
    torch::manual_seed(5);
    ef.net = evaluator::EvaluatorNet(ef.config);
    ef.mean.assign(205, 0.0);
    ef.std.assign(205, 1.0);
    std::vector<std::string> words = {"walk", "in", "circle", "wave", "the", "right"};
    std::vector<float> vec;
    for (size_t i = 0; i < words.size() * 4; ++i) vec.push_back(std::cos(0.7f * i));
    ef.vocab = text::WordVectors(words, vec, 4);
    x.evaluator = x.dir + "/ev.safetensors";
    evaluator::save_evaluator(x.evaluator, ef);
    // Benchmark: three covered texts, one clip each.
    core::write_file_atomic(x.dir + "/tiny.txt", kTimelines);
    eval::Benchmark b;
    b.name = "tiny";
    b.timelines = "tiny.txt";
    const std::vector<std::pair<std::string, BodyPartSet>> covered = {
        {"walk in a circle", body_part_bit(BodyPart::kLegs)},
        {"wave the right hand", body_part_bit(BodyPart::kRightArm)},
        {"raise the left arm", body_part_bit(BodyPart::kLeftArm)}};
    for (size_t i = 0; i < covered.size(); ++i) {
      eval::TextCoverage t;
      t.text = {covered[i].first, covered[i].second};
      t.ground_truth = {{"c" + std::to_string(i), 0, 50}};
      b.texts.push_back(t);
    }
    x.manifest = x.dir + "/tiny.json";
    b.save(x.manifest);
    return x;
  }();
  return f;
}

}  // namespace stmc::test
