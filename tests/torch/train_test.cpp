// The trainer (docs/training.md): the training forward vs the inference forward, masking of
// padded frames in the loss and its gradients, CFG dropout frequencies and crop lengths, the
// EMA and AdamW update math, config errors naming the field, exact resume from a checkpoint,
// checkpoint atomicity and the model-file export, and that the loss falls on a tiny overfit set.
// Everything runs on a tiny model and a synthetic data set built here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "motion/body_part_features.h"
#include "motion/smplrifke.h"
#include "motion_test_util.h"
#include "stmc/body_parts.h"
#include "stmc/error.h"
#include "test_support.h"
#include "text/tokenizer.h"
#include "train/adamw.h"
#include "train/crop_sampler.h"
#include "train/train_config.h"
#include "train/train_loop.h"
#include "train/trainer.h"
#include "train/training_batch.h"
#include "train/training_set.h"

namespace fs = std::filesystem;
using namespace stmc::train;

namespace {

constexpr int kDim = 8;  // word-vector width of the synthetic vocabulary

// Clips whose motion depends on the caption's word: feature k of frame f is
// sin(ω_word·f + k) (+ small noise), so a conditioned model can learn it.
TrainingSet synthetic_set(int n_train, int n_val, int min_frames, int max_frames, uint64_t seed) {
  TrainingSet ts;
  ts.label = "synthetic";
  const std::vector<std::string> words = {"walk", "run", "wave", "jump", "person", "forward"};
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> nd(0.f, 1.f);
  std::vector<float> vec;
  for (size_t i = 0; i < words.size() * kDim; ++i) vec.push_back(nd(rng));
  ts.vocab = stmc::text::WordVectors(words, vec, kDim);
  ts.mean.assign(kNumFeatures, 0.0);
  ts.std.assign(kNumFeatures, 1.0);
  std::uniform_int_distribution<int> len(min_frames, max_frames);
  for (int i = 0; i < n_train + n_val; ++i) {
    const int action = i % 4;
    TrainClip c;
    c.id = "clip" + std::to_string(i);
    c.offset = ts.n_frames();
    c.n_frames = len(rng);
    for (int f = 0; f < c.n_frames; ++f)
      for (int k = 0; k < kNumFeatures; ++k)
        ts.features.push_back(std::sin(0.1f * static_cast<float>(action + 1) * f + k) +
                              0.05f * nd(rng));
    c.captions.push_back(ts.make_caption("person " + words[action], 8));
    c.captions.push_back(ts.make_caption(words[action] + " forward", 8));
    (i < n_train ? ts.train : ts.val).push_back(std::move(c));
  }
  return ts;
}

TrainConfig tiny_config() {
  TrainConfig c = TrainConfig::from_json(nlohmann::json::parse(R"({
    "model": {"latent_dim": 32, "ff_size": 64, "num_layers": 2, "num_heads": 2,
              "n_text_tokens": 8, "max_len": 128, "tx_dim": 8},
    "optim": {"lr": 1e-3},
    "train": {"batch_size": 8, "max_steps": 100, "seed": 7, "ema_decay": 0.9,
              "val_every": 1000, "checkpoint_every": 1000, "log_every": 1000},
    "data": {"crop_min_s": 0.5, "crop_max_s": 2.0, "trans_min_s": 0.25, "trans_max_s": 1.0},
    "val": {"crops": 8, "timesteps": 2}})"),
                                         "tiny");
  return c;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const stmc::Error& e) {
    return e.what();
  }
  return "";
}

bool same(const stmc::io::SafeTensors& a, const stmc::io::SafeTensors& b) {
  if (a.names() != b.names()) return false;
  for (const auto& n : a.names())
    if (a.get(n).bytes != b.get(n).bytes) return false;
  return true;
}

}  // namespace

// A `stmc data build`-shaped folder: 4 clips (train, val, test, and a train clip too short for
// min_frames 5), raw features r·1000 + k, mean 1, std 2, a 2-word vocabulary.
std::string write_dataset_folder(const std::string& name, const std::string& index_json) {
  const std::string dir = stmc::test::temp_dir(name);
  std::vector<float> f;
  for (int r = 0; r < 25; ++r)
    for (int k = 0; k < kNumFeatures; ++k) f.push_back(static_cast<float>(r * 1000 + k));
  stmc::io::SafeTensors feats;
  feats.add("features", stmc::io::TensorData::from_f32({25, kNumFeatures}, f));
  feats.save(dir + "/features.safetensors");
  stmc::io::SafeTensors stats;
  stats.add("mean", stmc::io::TensorData::from_f64({kNumFeatures}, std::vector<double>(205, 1.0)));
  stats.add("std", stmc::io::TensorData::from_f64({kNumFeatures}, std::vector<double>(205, 2.0)));
  stats.save(dir + "/stats.safetensors");
  stmc::io::SafeTensors vocab;
  stmc::text::WordVectors({"walk", "wave"}, std::vector<float>(2 * kDim, 0.5f), kDim)
      .add_to(&vocab, "text");
  vocab.save(dir + "/vocab.safetensors");
  stmc::core::write_file_atomic(dir + "/index.json", index_json);
  return dir;
}

TEST(TrainingSetTest, LoadsADatasetFolderWithoutItsTestClips) {
  const std::string dir = write_dataset_folder("trainset_ok", R"({"n_frames": 25, "clips": [
    {"id": "a", "split": "train", "offset": 0, "n_frames": 8, "multi_action": true,
     "captions": [{"text": "walk", "parts": ["legs"]}, {"text": "wave jump"}]},
    {"id": "b", "split": "val", "offset": 8, "n_frames": 6,
     "captions": [{"text": "wave", "parts": ["right arm", "head"]}]},
    {"id": "c", "split": "test", "offset": 14, "n_frames": 7, "captions": [{"text": "walk"}]},
    {"id": "d", "split": "train", "offset": 21, "n_frames": 4, "captions": [{"text": "walk"}]}]})");
  const TrainingSet ts = TrainingSet::load_dir(dir, 8, /*min_frames=*/5);
  ASSERT_EQ(ts.train.size(), 1u);  // "d" is too short, "c" is a test clip
  ASSERT_EQ(ts.val.size(), 1u);
  const TrainClip& a = ts.train[0];
  EXPECT_EQ(a.id, "a");
  EXPECT_TRUE(a.multi_action);
  ASSERT_EQ(a.captions.size(), 2u);
  EXPECT_EQ(a.captions[0].parts, stmc::body_part_bit(stmc::BodyPart::kLegs));
  EXPECT_EQ(a.captions[1].parts, stmc::kAllBodyParts);  // no "parts": the whole body
  EXPECT_EQ(a.captions[1].ids.size(), 2u);              // "jump" is out of the vocabulary
  EXPECT_EQ(a.captions[1].ids[1], stmc::text::kUnknownToken);
  EXPECT_EQ(ts.val[0].captions[0].parts, stmc::body_part_bit(stmc::BodyPart::kRightArm) |
                                             stmc::body_part_bit(stmc::BodyPart::kHead));
  // Features normalized with the folder's statistics: (x − 1) / (2 + 1e-12).
  EXPECT_EQ(ts.n_frames(), 25);
  EXPECT_NEAR(ts.frame(9)[3], (9003.0 - 1.0) / 2.0, 1e-3);
  EXPECT_EQ(ts.vocab.size(), 2);

  const auto err = [](const std::string& name, const std::string& index) {
    const std::string d = write_dataset_folder(name, index);
    return error_of([&] { TrainingSet::load_dir(d, 8); });
  };
  // Fine-tuning normalizes with another dataset's statistics: (x − 3) / 4.
  stmc::io::SafeTensors other;
  other.add("mean", stmc::io::TensorData::from_f64({kNumFeatures}, std::vector<double>(205, 3.0)));
  other.add("std", stmc::io::TensorData::from_f64({kNumFeatures}, std::vector<double>(205, 4.0)));
  other.save(dir + "/other_stats.safetensors");
  const TrainingSet tso = TrainingSet::load_dir(dir, 8, 5, dir + "/other_stats.safetensors");
  EXPECT_NEAR(tso.frame(9)[3], (9003.0 - 3.0) / 4.0, 1e-3);
  EXPECT_EQ(tso.mean[7], 3.0);
  EXPECT_EQ(tso.fingerprint(), ts.fingerprint());
  stmc::io::SafeTensors short_stats;
  short_stats.add("mean", stmc::io::TensorData::from_f64({3}, {1, 2, 3}));
  short_stats.add("std", stmc::io::TensorData::from_f64({3}, {1, 2, 3}));
  short_stats.save(dir + "/short_stats.safetensors");
  EXPECT_NE(error_of([&] {
              TrainingSet::load_dir(dir, 8, 5, dir + "/short_stats.safetensors");
            }).find("short_stats.safetensors: \"mean\" and \"std\" must have 205 values"),
            std::string::npos);

  EXPECT_NE(err("trainset_part", R"({"n_frames": 25, "clips": [{"id": "a", "split": "train",
      "offset": 0, "n_frames": 8, "captions": [{"text": "walk", "parts": ["tail"]}]}]})")
                .find("unknown body part \"tail\""),
            std::string::npos);
  EXPECT_NE(err("trainset_rows", R"({"clips": [{"id": "a", "split": "train", "offset": 20,
      "n_frames": 8, "captions": [{"text": "walk"}]}]})")
                .find("outside the 25 rows"),
            std::string::npos);
  EXPECT_NE(err("trainset_noval", R"({"n_frames": 25, "clips": [{"id": "a", "split": "train",
      "offset": 0, "n_frames": 8, "captions": [{"text": "walk"}]}]})")
                .find("no validation clips"),
            std::string::npos);
  EXPECT_NE(err("trainset_field", R"({"n_frames": 25, "clips": [{"id": "a", "split": "train",
      "n_frames": 8, "captions": []}]})")
                .find("clips[0]: field \"offset\" is missing"),
            std::string::npos);
}

TEST(TrainForward, EqualsInferenceForwardInEvalMode) {
  stmc::model::MdmConfig mc = tiny_config().model;
  auto m = stmc::model::MdmModel::random(mc, 3);
  auto& net = m->module();
  torch::manual_seed(5);
  const int64_t b = 3, l = 12, k = 4;
  torch::Tensor x = torch::randn({b, l, 205});
  torch::Tensor mask = torch::ones({b, l}, torch::kBool);
  mask.index_put_({1, torch::indexing::Slice(7)}, false);
  torch::Tensor tx = torch::randn({b, k, kDim});
  torch::Tensor tx_mask = torch::ones({b, k}, torch::kBool);
  tx_mask.index_put_({0, torch::indexing::Slice(2)}, false);
  tx_mask.index_put_({2}, false);  // the empty text: every token masked
  tx = tx * tx_mask.unsqueeze(-1).to(torch::kFloat32);
  x = x * mask.unsqueeze(-1).to(torch::kFloat32);
  const torch::Tensor t = torch::tensor({0, 50, 99}, torch::kInt64);
  net->eval();
  const torch::Tensor a = net->forward(x, mask, t, tx, tx_mask);
  const torch::Tensor c = net->forward_train(x, mask, t, tx, tx_mask);
  const double err = (a - c).abs().max().item<double>();
  std::printf("[ train   ] training vs inference forward: max |diff| %.2e\n", err);
  EXPECT_LT(err, 1e-5);
  EXPECT_GT(a.abs().max().item<double>(), 1e-2);  // not trivially zero
  // The sampler's differentiable forward (reconstruction guidance): the same prediction, with
  // gradients to the input and none to the frozen weights.
  {
    torch::AutoGradMode grad_mode(true);
    stmc::sampler::DenoiserInput in{x.clone().requires_grad_(true), mask, t, tx, tx_mask};
    const torch::Tensor y = m->forward_differentiable(in);
    EXPECT_LT((y.detach() - a).abs().max().item<double>(), 1e-5);
    const torch::Tensor g = torch::autograd::grad({y.square().sum()}, {in.x})[0];
    EXPECT_GT(g.abs().max().item<double>(), 1e-4);
    for (const auto& p : net->parameters()) EXPECT_FALSE(p.requires_grad());
  }
  // Dropout is active in training mode and off in eval mode.
  net->train();
  const torch::Tensor d = net->forward_train(x, mask, t, tx, tx_mask);
  EXPECT_GT((d - c).abs().max().item<double>(), 1e-3);
}

TEST(TrainLoss, PaddedFramesAffectNeitherLossNorGradients) {
  const TrainingSet ts = synthetic_set(4, 1, 10, 30, 1);
  const TrainConfig cfg = tiny_config();
  auto m = stmc::model::MdmModel::random(cfg.model, 3);
  auto& net = m->module();
  net->eval();  // no dropout: masks would differ with the tensor shapes
  for (auto& p : net->parameters()) p.set_requires_grad(true);
  const auto sched = stmc::sampler::NoiseSchedule::cosine(100);
  const TextStats text = text_stats(ts);
  std::vector<CropSpec> crops = {{0, 0, 10, 0, false}, {1, 2, 6, 1, false}, {2, 0, 8, -1, false}};
  TrainBatch b = make_batch(ts, ts.train, crops, text, cfg.model.n_text_tokens);
  const torch::Tensor t = torch::tensor({3, 40, 90}, torch::kInt64);
  torch::manual_seed(9);
  const torch::Tensor noise = torch::randn_like(b.x0);

  auto loss_and_grads = [&](const TrainBatch& bb, const torch::Tensor& nn) {
    net->zero_grad();
    torch::Tensor loss = diffusion_loss(*net, bb, t, nn, sched);
    loss.backward();
    std::vector<torch::Tensor> g;
    for (auto& p : net->parameters()) g.push_back(p.grad().clone());
    return std::make_pair(loss.item<double>(), g);
  };
  const auto [loss_a, grads_a] = loss_and_grads(b, noise);

  // Longer padding filled with garbage in x0 and in the noise.
  TrainBatch p = b;
  const int64_t extra = 5, l = b.x0.size(1);
  p.x0 = torch::cat({b.x0, torch::zeros({3, extra, 205})}, 1);
  p.mask = torch::cat({b.mask, torch::zeros({3, extra}, torch::kBool)}, 1);
  const torch::Tensor pad = p.mask.logical_not().unsqueeze(-1).to(torch::kFloat32);
  p.x0 = p.x0 + 1e3 * pad;
  torch::Tensor noise_p = torch::cat({noise, torch::zeros({3, extra, 205})}, 1) + 77.0 * pad;
  const auto [loss_b, grads_b] = loss_and_grads(p, noise_p);
  std::printf("[ train   ] loss %.6f with %lld frames, %.6f with %lld (garbage padding)\n", loss_a,
              static_cast<long long>(l), loss_b, static_cast<long long>(l + extra));
  EXPECT_NEAR(loss_a, loss_b, 1e-6 * std::abs(loss_a));
  double max_diff = 0, max_g = 0;
  for (size_t i = 0; i < grads_a.size(); ++i) {
    max_diff = std::max(max_diff, (grads_a[i] - grads_b[i]).abs().max().item<double>());
    max_g = std::max(max_g, grads_a[i].abs().max().item<double>());
  }
  EXPECT_GT(max_g, 1e-4);
  EXPECT_LT(max_diff, 1e-5 * max_g);
  // The loss is the mean over valid entries: recomputed by hand.
  torch::NoGradGuard ng;
  const torch::Tensor xt = q_sample(b, t, noise, sched);
  const torch::Tensor pred = net->forward_train(xt, b.mask, t, b.tx, b.tx_mask);
  double se = 0;
  int64_t n = 0;
  for (int i = 0; i < 3; ++i) {
    const int len = crops[i].length;
    se += (pred[i].narrow(0, 0, len) - b.x0[i].narrow(0, 0, len)).pow(2).sum().item<double>();
    n += len * 205;
  }
  EXPECT_NEAR(loss_a, se / n, 1e-6 * loss_a);
  // Min-SNR-γ weighting: each example's squared error times min(SNR_t, γ)/γ, recomputed by hand
  // from the cosine schedule's ᾱ.
  const double gamma = 5.0;
  const torch::Tensor w = loss_weights(t, sched, gamma);
  double se_w = 0;
  for (int i = 0; i < 3; ++i) {
    const int len = crops[i].length;
    const auto k = static_cast<size_t>(t[i].item<int64_t>());
    const double ab = sched.sqrt_alphas_cumprod()[k] * sched.sqrt_alphas_cumprod()[k];
    const double expect_w = std::min(ab / (1.0 - ab), gamma) / gamma;
    EXPECT_NEAR(w[i].item<double>(), expect_w, 1e-6) << "t=" << k;
    se_w += expect_w *
            (pred[i].narrow(0, 0, len) - b.x0[i].narrow(0, 0, len)).pow(2).sum().item<double>();
  }
  EXPECT_DOUBLE_EQ(w[0].item<double>(), 1.0);  // t = 3: SNR far above γ
  EXPECT_LT(w[1].item<double>(), 1.0);         // t = 40: SNR ≈ 2.3 < γ
  EXPECT_LT(w[2].item<double>(), 0.01);        // t = 90: nearly pure noise
  LossOptions min_snr;
  min_snr.min_snr_gamma = gamma;
  const double loss_w = diffusion_loss(*net, b, t, noise, sched, min_snr).item<double>();
  EXPECT_NEAR(loss_w, se_w / n, 1e-6 * loss_w);
  EXPECT_LT(loss_w, loss_a);
  EXPECT_TRUE(loss_weights(t, sched, 0).equal(torch::ones({3})));  // γ = 0: uniform
  // The empty text has no valid token; captions have their word count.
  EXPECT_EQ(b.tx_mask[2].sum().item<int64_t>(), 0);
  EXPECT_EQ(b.tx_mask[0].sum().item<int64_t>(), 2);
  EXPECT_EQ(b.tx.size(1), cfg.model.n_text_tokens);  // fixed text length: fixed PE offsets
}

// The foot displacement in the loss is the decoded world displacement of the ankles and feet:
// its norm equals |J_{t+1} − J_t| of the joints the features came from, on a turning, walking,
// bobbing synthetic motion.
TEST(TrainLoss, FootDisplacementIsTheWorldFootMotion) {
  const int T = 40;
  const auto sm = stmc::test::synth_motion(T, 5, [](int t) { return 0.3 + 0.08 * t; });
  const std::vector<double> f = stmc::motion::smplrifke::encode(sm.poses, sm.joints, T);
  std::vector<float> ff(f.begin(), f.end());
  const torch::Tensor u = torch::from_blob(ff.data(), {1, T, 205}, torch::kFloat32).clone();
  const torch::Tensor d = foot_displacement(u);  // [1, T−1, 4, 3]
  ASSERT_EQ(d.sizes(), (std::vector<int64_t>{1, T - 1, 4, 3}));
  const int joints[4] = {7, 8, 10, 11};
  double max_err = 0, max_speed = 0;
  for (int t = 0; t + 1 < T; ++t) {
    for (int k = 0; k < 4; ++k) {
      double sq = 0;
      for (int a = 0; a < 3; ++a) {
        const double dj = sm.joints[(static_cast<size_t>(t + 1) * 24 + joints[k]) * 3 + a] -
                          sm.joints[(static_cast<size_t>(t) * 24 + joints[k]) * 3 + a];
        sq += dj * dj;
      }
      const double got = d[0][t][k].norm().item<double>();
      max_err = std::max(max_err, std::abs(got - std::sqrt(sq)));
      max_speed = std::max(max_speed, std::sqrt(sq));
    }
  }
  std::printf("[ train   ] foot displacement vs FK: max |err| %.2e m (max step %.3f m)\n", max_err,
              max_speed);
  EXPECT_GT(max_speed, 0.02);
  EXPECT_LT(max_err, 1e-5);
}

// The extra loss terms: root_weight scales the root features' squared error, the foot term is 0
// for a perfect prediction, grows with a sliding foot, weighs contact frames more with
// foot_contact_weight and ignores padded frame pairs.
TEST(TrainLoss, RootWeightAndFootTerms) {
  const TrainingSet ts = synthetic_set(4, 1, 10, 30, 1);
  const TrainConfig cfg = tiny_config();
  auto m = stmc::model::MdmModel::random(cfg.model, 3);
  auto& net = m->module();
  net->eval();
  const auto sched = stmc::sampler::NoiseSchedule::cosine(100);
  const TextStats text = text_stats(ts);
  std::vector<CropSpec> crops = {{0, 0, 10, 0, false}, {1, 2, 6, 1, false}};
  const TrainBatch b = make_batch(ts, ts.train, crops, text, cfg.model.n_text_tokens);
  const torch::Tensor t = torch::tensor({3, 40}, torch::kInt64);
  torch::manual_seed(9);
  const torch::Tensor noise = torch::randn_like(b.x0);
  torch::NoGradGuard ng;
  const torch::Tensor pred =
      net->forward_train(q_sample(b, t, noise, sched), b.mask, t, b.tx, b.tx_mask);
  const torch::Tensor msk = b.mask.unsqueeze(-1).to(torch::kFloat32);
  const double root_se = ((pred - b.x0) * msk).narrow(2, 0, 4).pow(2).sum().item<double>();
  const double all_se = ((pred - b.x0) * msk).pow(2).sum().item<double>();
  // The default options: the plain masked sum of squared errors.
  LossOptions plain;
  EXPECT_NEAR(diffusion_loss_sum(*net, b, t, noise, sched, plain).item<double>(), all_se, 1e-4);
  // root_weight w adds (w − 1)·(the root features' squared error).
  LossOptions root = plain;
  root.root_weight = 10;
  EXPECT_NEAR(diffusion_loss_sum(*net, b, t, noise, sched, root).item<double>(),
              all_se + 9 * root_se, 1e-4 * all_se);
  // Foot terms on hand-made predictions.
  LossOptions foot;
  foot.foot_velocity_weight = 1;
  foot.mean = torch::tensor(ts.mean, torch::kFloat64).to(torch::kFloat32);
  foot.std = torch::tensor(ts.std, torch::kFloat64).to(torch::kFloat32);
  EXPECT_DOUBLE_EQ(foot_loss_per_example(b.x0, b, foot).abs().max().item<double>(), 0.0);
  // A 2 cm/frame pelvis slide (local velocity x) moves all four joints by 2 cm a frame: each
  // valid pair costs 4 joints · (2 cm / 1 cm)² = 16.
  torch::Tensor slide = b.x0.clone();
  slide.select(2, 1).add_(0.02 / (foot.std[1].item<double>() + 1e-12));
  const torch::Tensor fl = foot_loss_per_example(slide, b, foot);
  EXPECT_NEAR(fl[0].item<double>(), 16.0 * 9, 1e-2);  // 10 valid frames: 9 pairs
  EXPECT_NEAR(fl[1].item<double>(), 16.0 * 5, 1e-2);  // 6 valid frames, padding ignored
  // Contact weighting only adds on frames where the data's foot moves under 1 cm/frame.
  LossOptions contact = foot;
  contact.foot_contact_weight = 3;
  const torch::Tensor fc = foot_loss_per_example(slide, b, contact);
  const torch::Tensor u = b.x0 * (foot.std + 1e-12).view({1, 1, -1}) + foot.mean.view({1, 1, -1});
  const torch::Tensor still =
      (foot_displacement(u).norm(2, 3) < 0.01).to(torch::kFloat32).narrow(1, 0, 9)[0].sum();
  EXPECT_NEAR(fc[0].item<double>(), 16.0 * 9 + 3 * 4.0 * still.item<double>(), 1e-2);
  // Part of the total loss: diffusion_loss_sum adds it per example.
  const double with_foot = diffusion_loss_sum(*net, b, t, noise, sched, foot).item<double>();
  EXPECT_NEAR(with_foot - all_se, foot_loss_per_example(pred, b, foot).sum().item<double>(),
              1e-3 * with_foot);
  // Config fields, checked.
  EXPECT_NE(error_of([] {
              TrainConfig::from_json({{"optim", {{"root_weight", 0}}}}, "c");
            }).find("optim.root_weight"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              TrainConfig::from_json({{"optim", {{"foot_contact_weight", -1}}}}, "c");
            }).find("optim.foot_contact_weight"),
            std::string::npos);
}

TEST(TrainCrops, CfgDropoutFrequenciesAndLengths) {
  TrainConfig cfg = TrainConfig::from_json(nlohmann::json::object(), "defaults");
  std::vector<TrainClip> clips(3);
  clips[0].n_frames = 400;  // long: 2-10 s crops
  clips[1].n_frames = 30;   // shorter than 2 s: whole
  clips[2].n_frames = 150;
  clips[2].multi_action = true;  // whole (under 10 s)
  for (auto& c : clips) c.captions.resize(3);
  CropSampler s(cfg);
  Rng rng(42);
  const int n = 40000;
  int empty = 0, trans = 0, cond = 0;
  double cond_len = 0;
  int cap_hist[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const CropSpec c = s.sample(rng, clips, 0);
    ASSERT_GE(c.start, 0);
    ASSERT_LE(c.start + c.length, 400);
    if (c.caption < 0) ++empty;
    if (c.transition) {
      ++trans;
      ASSERT_EQ(c.caption, -1);
      ASSERT_GE(c.length, 10);
      ASSERT_LE(c.length, 60);
    } else {
      ASSERT_GE(c.length, 40);
      ASSERT_LE(c.length, 200);
      if (c.caption >= 0) {
        ++cond;
        cond_len += c.length;
        ++cap_hist[c.caption];
      }
    }
  }
  const double p_empty = static_cast<double>(empty) / n, p_trans = static_cast<double>(trans) / n;
  std::printf("[ train   ] %d samples: P(empty) %.4f, P(transition) %.4f, mean crop %.1f frames\n",
              n, p_empty, p_trans, cond_len / cond);
  EXPECT_NEAR(p_empty, 0.10, 0.006);  // ~4 standard errors
  EXPECT_NEAR(p_trans, 0.05, 0.0045);
  EXPECT_NEAR(cond_len / cond, 120.0, 1.5);  // uniform on 40..200
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(cap_hist[k] / static_cast<double>(cond), 1.0 / 3, 0.02);
  // Length histogram: uniform over 40..200 (four equal bins).
  int bins[4] = {0, 0, 0, 0};
  Rng r2(3);
  for (int i = 0; i < 20000; ++i) {
    const CropSpec c = s.sample_conditioned(r2, clips, 0, true);
    ++bins[std::min(3, (c.length - 40) * 4 / 161)];
  }
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(bins[k] / 20000.0, 0.25, 0.02);
  for (int i = 0; i < 200; ++i) {
    const CropSpec a = s.sample_conditioned(rng, clips, 1, true);
    EXPECT_EQ(a.length, 30);
    const CropSpec b = s.sample_conditioned(rng, clips, 2, true);
    EXPECT_EQ(b.length, 150);
    EXPECT_EQ(b.start, 0);
  }
}

TEST(TrainCrops, RareActionsAreRepeatedPerEpoch) {
  std::vector<TrainClip> clips(9);
  for (int i = 0; i < 6; ++i) clips[i].action_key = "walk";
  clips[6].action_key = "bow";
  clips[7].action_key = "bow";
  clips[8].action_key = "";  // unlabelled: once
  EXPECT_EQ(epoch_slots(clips, 0), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8}));
  // min 5: walk (6 clips) once, bow (2 clips) ceil(5/2) = 3 times each.
  EXPECT_EQ(epoch_slots(clips, 5), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 6, 6, 7, 7, 7, 8}));
  // The repeat is capped: min 100 gives walk ceil(100/6) = 17 -> 8, bow 8.
  const std::vector<int> capped = epoch_slots(clips, 100);
  EXPECT_EQ(std::count(capped.begin(), capped.end(), 0), kMaxActionRepeat);
  EXPECT_EQ(std::count(capped.begin(), capped.end(), 7), kMaxActionRepeat);
  EXPECT_EQ(std::count(capped.begin(), capped.end(), 8), 1);
  // A larger cap (data.balance_max_repeat): walk ceil(100/6) = 17, bow ceil(100/2) = 50 -> 20.
  const std::vector<int> wide = epoch_slots(clips, 100, 20);
  EXPECT_EQ(std::count(wide.begin(), wide.end(), 0), 17);
  EXPECT_EQ(std::count(wide.begin(), wide.end(), 7), 20);
  EXPECT_EQ(std::count(wide.begin(), wide.end(), 8), 1);
  // Weighted clips (stylized, weight 0.5): bow's 3 repeats become round(1.5) = 2, and a
  // weighted clip visited once stays once.
  std::vector<TrainClip> weighted = clips;
  weighted[7].weight = 0.5;
  weighted[0].weight = 0.5;
  EXPECT_EQ(epoch_slots(weighted, 5), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 6, 6, 7, 7, 8}));
  const std::vector<int> wcapped = epoch_slots(weighted, 100);
  EXPECT_EQ(std::count(wcapped.begin(), wcapped.end(), 7), kMaxActionRepeat / 2);
  EXPECT_EQ(std::count(wcapped.begin(), wcapped.end(), 0), kMaxActionRepeat / 2);
  EXPECT_EQ(
      TrainConfig::from_json({{"data", {{"balance_max_repeat", 16}}}}, "c").balance_max_repeat, 16);
  EXPECT_NE(error_of([] {
              TrainConfig::from_json({{"data", {{"balance_max_repeat", 0}}}}, "c");
            }).find("data.balance_max_repeat"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              TrainConfig::from_json({{"data", {{"balance_min_clips", -2}}}}, "c");
            }).find("data.balance_min_clips"),
            std::string::npos);
}

TEST(TrainCrops, ClipOrderVisitsEveryClipPerEpochAndRestores) {
  ClipOrder o(7, 3);
  std::vector<int> seen;
  for (int i = 0; i < 14; ++i) seen.push_back(o.next());
  std::vector<int> e0(seen.begin(), seen.begin() + 7), e1(seen.begin() + 7, seen.end());
  std::sort(e0.begin(), e0.end());
  std::sort(e1.begin(), e1.end());
  EXPECT_EQ(e0, (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(e1, e0);
  ClipOrder a(7, 3), b(7, 3);
  for (int i = 0; i < 10; ++i) a.next();
  b.restore(a.epoch(), a.position());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.next(), b.next());
}

TEST(TrainOptim, EmaAndAdamWMath) {
  EXPECT_DOUBLE_EQ(ema_decay_at(0.999, 0), 0.1);
  EXPECT_DOUBLE_EQ(ema_decay_at(0.999, 90), 91.0 / 100.0);
  EXPECT_DOUBLE_EQ(ema_decay_at(0.999, 1000000), 0.999);
  std::vector<torch::Tensor> ema = {torch::tensor({1.0f, 2.0f})};
  const std::vector<torch::Tensor> p = {torch::tensor({3.0f, -2.0f})};
  ema_update(ema, p, 0.75);
  EXPECT_FLOAT_EQ(ema[0][0].item<float>(), 0.75f * 1 + 0.25f * 3);
  EXPECT_FLOAT_EQ(ema[0][1].item<float>(), 0.75f * 2 + 0.25f * -2);

  // Ours against libtorch's AdamW over a few steps with changing gradients.
  torch::manual_seed(1);
  torch::Tensor w0 = torch::randn({5, 3});
  torch::Tensor a = w0.clone().set_requires_grad(true), b = w0.clone().set_requires_grad(true);
  AdamW ours({a}, AdamWOptions{0.01, 0.9, 0.999, 1e-8});
  torch::optim::AdamW ref({b}, torch::optim::AdamWOptions(1e-2).weight_decay(0.01));
  for (int k = 0; k < 6; ++k) {
    const torch::Tensor g = torch::randn({5, 3});
    a.mutable_grad() = g.clone();
    b.mutable_grad() = g.clone();
    ours.step(1e-2);
    ref.step();
  }
  const double err = (a - b).abs().max().item<double>();
  std::printf("[ train   ] AdamW vs torch::optim::AdamW after 6 steps: max |diff| %.2e\n", err);
  EXPECT_LT(err, 1e-6);
  EXPECT_GT((a - w0).abs().max().item<double>(), 1e-3);
}

TEST(TrainConfigTest, ErrorsNameTheField) {
  auto err = [](const char* json) {
    return error_of([&] { TrainConfig::from_json(nlohmann::json::parse(json), "cfg.json"); });
  };
  EXPECT_NE(err(R"({"train": {"batch_size": 0}})").find("train.batch_size"), std::string::npos);
  EXPECT_NE(err(R"({"optim": {"lrr": 1}})").find("\"lrr\""), std::string::npos);
  EXPECT_NE(err(R"({"optim": {"lr": "fast"}})").find("optim.lr"), std::string::npos);
  EXPECT_NE(err(R"({"data": {"drop_cond": 1.5}})").find("data.drop_cond"), std::string::npos);
  EXPECT_NE(err(R"({"data": {"crop_min_s": 5, "crop_max_s": 3}})").find("data.crop_max_s"),
            std::string::npos);
  EXPECT_NE(err(R"({"model": {"latent_dim": 30, "num_heads": 4}})").find("num_heads"),
            std::string::npos);
  EXPECT_NE(err(R"({"model": {"layers": 4}})").find("\"layers\""), std::string::npos);
  EXPECT_NE(err(R"({"modle": {}})").find("\"modle\""), std::string::npos);
  EXPECT_NE(err(R"({"model": {"max_len": 100}})").find("model.max_len"), std::string::npos);
  EXPECT_NE(err(R"({"optim": {"min_snr_gamma": -1}})").find("optim.min_snr_gamma"),
            std::string::npos);
  EXPECT_NE(err(R"({"optim": {"lr": 1e-4, "lr_final": 2e-4}})").find("optim.lr_final"),
            std::string::npos);
  EXPECT_NE(err(R"({"optim": {"lr_decay_steps": 10.5}})").find("optim.lr_decay_steps"),
            std::string::npos);
  EXPECT_NE(err(R"({"sampling": {"guidance": -1}})").find("sampling.guidance"), std::string::npos);
  EXPECT_NE(err(R"({"sampling": {"steps": 5}})").find("\"steps\""), std::string::npos);
  EXPECT_EQ(err(R"({"sampling": {"guidance": 3}})"), "");
  EXPECT_NE(err(R"({"sampling": {"sampler": "euler"}})").find("sampling.sampler"),
            std::string::npos);
  EXPECT_NE(err(R"({"sampling": {"switch_t": 100}})").find("sampling.switch_t"), std::string::npos);
  EXPECT_EQ(err(R"({"sampling": {"sampler": "hybrid", "switch_t": 50}})"), "");
  EXPECT_NE(err(R"({"sampling": {"context": "mine"}})").find("sampling.context"),
            std::string::npos);
  EXPECT_EQ(err(R"({"sampling": {"context": "own"}})"), "");
  EXPECT_EQ(err(R"({})"), "");
  // Every shipped config loads (the phases of scripts/train_default_model.sh, the fine-tunes and
  // configs/experiments/).
  int n_configs = 0;
  for (const auto& e :
       std::filesystem::recursive_directory_iterator(stmc::test::source_dir() + "/configs")) {
    if (e.path().extension() != ".json") continue;
    ++n_configs;
    EXPECT_EQ(error_of([&] { TrainConfig::load(e.path().string()); }), "") << e.path();
  }
  EXPECT_GE(n_configs, 12);
  // JSON round trip.
  const TrainConfig c = tiny_config();
  EXPECT_EQ(TrainConfig::from_json(c.to_json(), "rt").to_json(), c.to_json());
}

TEST(TrainConfigTest, LearningRateWarmsUpThenDecaysByCosine) {
  TrainConfig c;
  c.lr = 2e-4;
  EXPECT_DOUBLE_EQ(c.lr_at(0), 2e-4);  // neither: the reference's constant lr
  EXPECT_DOUBLE_EQ(c.lr_at(123456), 2e-4);
  c.warmup_steps = 10;
  EXPECT_DOUBLE_EQ(c.lr_at(0), 2e-5);
  EXPECT_DOUBLE_EQ(c.lr_at(4), 1e-4);
  EXPECT_DOUBLE_EQ(c.lr_at(9), 2e-4);
  c.lr_decay_start = 100;
  c.lr_decay_steps = 50;
  c.lr_final = 2e-5;
  EXPECT_DOUBLE_EQ(c.lr_at(100), 2e-4);
  EXPECT_NEAR(c.lr_at(125), 0.5 * (2e-4 + 2e-5), 1e-12);  // half-way down the cosine
  // 12 of 50 steps down: lr_final + (lr − lr_final) · (1 + cos(π·12/50)) / 2.
  EXPECT_NEAR(c.lr_at(112), 2e-5 + 1.8e-4 * 0.5 * (1 + std::cos(M_PI * 12 / 50.0)), 1e-12);
  EXPECT_DOUBLE_EQ(c.lr_at(150), 2e-5);
  EXPECT_DOUBLE_EQ(c.lr_at(10000), 2e-5);  // held after the decay
  for (int64_t k = 100; k < 150; ++k) EXPECT_GT(c.lr_at(k), c.lr_at(k + 1)) << k;
  const TrainConfig rt = TrainConfig::from_json(c.to_json(), "rt");
  EXPECT_DOUBLE_EQ(rt.lr_at(125), c.lr_at(125));
}

TEST(Trainer, LossFallsOnTinyOverfitSet) {
  const TrainingSet ts = synthetic_set(8, 4, 20, 40, 2);
  TrainConfig cfg = tiny_config();
  cfg.val_crops = 16;
  Trainer tr(cfg, ts);
  const ValLoss before = tr.validate();
  double first = 0, last = 0;
  for (int i = 0; i < 150; ++i) {
    const double l = tr.step();
    if (i < 10) first += l / 10;
    if (i >= 140) last += l / 10;
  }
  const ValLoss after = tr.validate();
  std::printf("[ train   ] tiny overfit: train loss %.3f -> %.3f, val %.3f -> %.3f (ema %.3f)\n",
              first, last, before.model, after.model, after.ema);
  EXPECT_LT(last, 0.6 * first);
  EXPECT_LT(after.model, 0.7 * before.model);
  EXPECT_LT(after.ema, 0.8 * before.ema);
  EXPECT_EQ(tr.steps_done(), 150);
  // The per-t EMA losses cover the grid in order and average to the EMA loss (equal-sized sets).
  ASSERT_EQ(after.ema_by_t.size(), static_cast<size_t>(cfg.val_timesteps));
  ASSERT_EQ(after.t.size(), after.ema_by_t.size());
  double mean_t = 0;
  for (size_t q = 0; q < after.t.size(); ++q) {
    if (q > 0) {
      EXPECT_GT(after.t[q], after.t[q - 1]);
    }
    mean_t += after.ema_by_t[q] / static_cast<double>(after.t.size());
  }
  EXPECT_NEAR(mean_t, after.ema, 1e-9 * after.ema);
}

double max_weight_diff(const stmc::io::SafeTensors& a, const stmc::io::SafeTensors& b,
                       double* max_abs) {
  double d = 0;
  *max_abs = 0;
  for (const auto& n : a.names()) {
    const auto& x = a.get(n);
    const auto& y = b.get(n);
    const auto* px = reinterpret_cast<const float*>(x.bytes.data());
    const auto* py = reinterpret_cast<const float*>(y.bytes.data());
    for (size_t i = 0; i < x.bytes.size() / sizeof(float); ++i) {
      d = std::max(d, static_cast<double>(std::abs(px[i] - py[i])));
      *max_abs = std::max(*max_abs, static_cast<double>(std::abs(px[i])));
    }
  }
  return d;
}

TEST(Trainer, MicroBatchesGiveTheOneBatchStep) {
  // Without dropout the length-sorted chunks with accumulated gradients are the same step as
  // one padded batch (same t and noise streams): the first step's loss and gradients agree to
  // float rounding; later steps (after Adam, which amplifies rounding in near-zero gradients)
  // keep the same loss.
  const TrainingSet ts = synthetic_set(12, 2, 10, 40, 5);
  TrainConfig cfg = tiny_config();
  cfg.model.dropout = 0;
  cfg.min_snr_gamma = 5;
  TrainConfig split = cfg;
  split.micro_batches = 3;
  // One trainer after the other: both draw from libtorch's default generator, which each
  // constructor seeds.
  std::vector<double> la, lb;
  stmc::io::SafeTensors ga, gb;
  {
    Trainer a(cfg, ts);
    for (int i = 0; i < 3; ++i) {
      la.push_back(a.step());
      if (i == 0) ga = a.gradients();
    }
  }
  {
    Trainer b(split, ts);
    for (int i = 0; i < 3; ++i) {
      lb.push_back(b.step());
      if (i == 0) gb = b.gradients();
    }
  }
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(la[i], lb[i], (i == 0 ? 1e-5 : 1e-3) * la[i]) << "step " << i;
  double scale = 0;
  const double diff = max_weight_diff(ga, gb, &scale);
  std::printf(
      "[ train   ] micro-batches 3 vs 1: loss %.6f vs %.6f, max gradient difference %.2e "
      "of %.2e\n",
      la[0], lb[0], diff, scale);
  EXPECT_GT(scale, 1e-4);
  EXPECT_LT(diff, 1e-4 * scale);
  // Config errors name the field.
  EXPECT_NE(error_of([&] {
              TrainConfig::from_json(nlohmann::json::parse(R"({"train": {"micro_batches": 0}})"),
                                     "cfg.json");
            }).find("train.micro_batches"),
            std::string::npos);
}

TEST(Trainer, ResumeFromCheckpointIsExact) {
  const TrainingSet ts = synthetic_set(6, 2, 20, 40, 3);
  const TrainConfig cfg = tiny_config();
  const std::string dir = stmc::test::temp_dir("train_resume");
  const std::string ckpt = dir + "/checkpoint.safetensors";
  const int n = 8;
  stmc::io::SafeTensors straight, straight_ema;
  {
    Trainer a(cfg, ts);
    for (int i = 0; i < n; ++i) a.step();
    straight = a.weights(false);
    straight_ema = a.weights(true);
  }
  {
    Trainer b(cfg, ts);
    for (int i = 0; i < n / 2; ++i) b.step();
    b.validate();  // validation must not disturb the training streams
    b.save_checkpoint(ckpt);
    for (int i = 0; i < 3; ++i) b.step();  // work after the checkpoint, lost by the "kill"
  }
  for (const auto& e : fs::directory_iterator(dir))  // the write left no temporary file
    EXPECT_EQ(e.path().filename().string(), "checkpoint.safetensors");
  Trainer c(cfg, ts);
  c.load_checkpoint(ckpt);
  EXPECT_EQ(c.steps_done(), n / 2);
  for (int i = 0; i < n / 2; ++i) c.step();
  EXPECT_TRUE(same(c.weights(false), straight));
  EXPECT_TRUE(same(c.weights(true), straight_ema));
  EXPECT_FALSE(same(c.weights(false), c.weights(true)));
  std::printf("[ train   ] %d steps straight == %d + checkpoint/resume + %d, bit for bit\n", n,
              n / 2, n / 2);

  // A truncated checkpoint is refused, naming the file; another model config too.
  const std::string bytes = stmc::core::read_file(ckpt);
  stmc::core::write_file_atomic(dir + "/cut.safetensors", bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(error_of([&] { c.load_checkpoint(dir + "/cut.safetensors"); }).find("cut.safetensors"),
            std::string::npos);
  TrainConfig other = cfg;
  other.model.num_layers = 1;
  Trainer d(other, ts);
  EXPECT_NE(error_of([&] { d.load_checkpoint(ckpt); }).find("\"model\""), std::string::npos);
}

// Fine-tuning (--init-from): another run's weights, EMA, optimizer and step on other data; a
// plain resume on that data is refused, and so is one whose motion normalizer differs.
TEST(Trainer, FineTuneStartsFromAnotherRunsCheckpoint) {
  const TrainingSet base = synthetic_set(6, 2, 20, 40, 3);
  const TrainingSet more = synthetic_set(9, 2, 20, 40, 5);
  const TrainConfig cfg = tiny_config();
  const std::string dir = stmc::test::temp_dir("train_finetune");
  const std::string ckpt = dir + "/base.safetensors";
  stmc::io::SafeTensors w, w_ema;
  {
    Trainer a(cfg, base);
    for (int i = 0; i < 3; ++i) a.step();
    a.save_checkpoint(ckpt);
    w = a.weights(false);
    w_ema = a.weights(true);
  }
  Trainer b(cfg, more);
  EXPECT_NE(error_of([&] { b.load_checkpoint(ckpt); }).find("trained on other data"),
            std::string::npos);
  Trainer c(cfg, more);
  c.load_checkpoint(ckpt, /*fine_tune=*/true);
  EXPECT_EQ(c.steps_done(), 3);
  EXPECT_TRUE(same(c.weights(false), w));
  EXPECT_TRUE(same(c.weights(true), w_ema));
  EXPECT_TRUE(std::isfinite(c.step()));
  EXPECT_EQ(c.steps_done(), 4);
  EXPECT_FALSE(same(c.weights(false), w));

  TrainingSet shifted = base;  // same clips, another normalizer
  shifted.mean[5] += 0.5;
  Trainer d(cfg, shifted);
  EXPECT_NE(error_of([&] { d.load_checkpoint(ckpt); }).find("\"motion_normalizer\" (feature 5)"),
            std::string::npos);

  RunOptions opt;
  opt.out_dir = dir + "/ft";
  opt.init_from = ckpt;
  opt.max_steps = 5;
  EXPECT_EQ(run_training(cfg, more, opt).steps, 5);
  opt.resume = true;
  EXPECT_NE(error_of([&] { run_training(cfg, more, opt); }).find("not both"), std::string::npos);
  opt.init_from.clear();
  opt.max_steps = 6;
  EXPECT_EQ(run_training(cfg, more, opt).steps, 6);  // the fine-tune resumes on its own data
  RunOptions missing;
  missing.out_dir = dir + "/none";
  missing.init_from = dir + "/nothing.safetensors";
  EXPECT_NE(error_of([&] { run_training(cfg, more, missing); }).find("nothing.safetensors"),
            std::string::npos);
}

TEST(Trainer, RunLoopResumesAndExportsTheEmaModel) {
  const TrainingSet ts = synthetic_set(6, 2, 20, 40, 4);
  TrainConfig cfg = tiny_config();
  cfg.val_every = 3;
  cfg.checkpoint_every = 3;
  const std::string dir = stmc::test::temp_dir("train_loop");
  RunOptions opt;
  opt.out_dir = dir + "/a";
  opt.max_steps = 4;
  const RunResult r1 = run_training(cfg, ts, opt);
  EXPECT_EQ(r1.steps, 4);
  // A second run without --resume refuses to overwrite; --resume continues to the new total.
  EXPECT_NE(error_of([&] { run_training(cfg, ts, opt); }).find("--resume"), std::string::npos);
  opt.resume = true;
  opt.max_steps = 6;
  const RunResult r2 = run_training(cfg, ts, opt);
  EXPECT_EQ(r2.steps, 6);
  EXPECT_EQ(r2.trained, 2);
  RunOptions fresh;
  fresh.out_dir = dir + "/b";
  fresh.max_steps = 6;
  const RunResult r3 = run_training(cfg, ts, fresh);
  EXPECT_DOUBLE_EQ(r2.val.ema, r3.val.ema);  // 4 + resume + 2 == 6 straight
  // The exported model file is the EMA, readable as a model, with the vocabulary inside.
  const auto mf = stmc::model::ModelFile::load(dir + "/a/model.safetensors");
  EXPECT_EQ(mf.text_encoder.kind, stmc::model::kGloveWordsKind);
  EXPECT_TRUE(mf.tensors.has("text_vocab.words"));
  const auto vocab = stmc::text::WordVectors::from(mf.tensors, "text_vocab");
  EXPECT_EQ(vocab.size(), ts.vocab.size());
  auto m = stmc::model::MdmModel::from_model_file(mf, "exported");
  EXPECT_FALSE(mf.sampling.guidance) << "the config names no sampling.guidance";
  // A config's sampling.guidance is written into the exported file (here by a resume that
  // trains no step, as the shipped model's last phase is re-exported).
  TrainConfig guided = cfg;
  guided.sampling_guidance = 3.0;
  guided.sampling_sampler = "hybrid";
  guided.sampling_switch_t = 40;
  guided.sampling_context = "own";
  const RunResult again = run_training(guided, ts, opt);
  EXPECT_EQ(again.steps, 6);
  EXPECT_EQ(again.trained, 0);
  const auto mg = stmc::model::ModelFile::load(dir + "/a/model.safetensors");
  EXPECT_EQ(mg.sampling.guidance.value_or(0), 3.0);
  EXPECT_EQ(mg.sampling.sampler.value_or(""), "hybrid");
  EXPECT_EQ(mg.sampling.switch_t.value_or(0), 40);
  EXPECT_EQ(mg.sampling.context.value_or(""), "own");
  EXPECT_EQ(mg.tensors.get("denoiser.to_skel_layer.bias").bytes,
            mf.tensors.get("denoiser.to_skel_layer.bias").bytes);
  const auto hist = nlohmann::json::parse(stmc::core::read_file(dir + "/a/history.json"));
  EXPECT_EQ(hist.back().at("step").get<int>(), 6);
  EXPECT_GE(hist.size(), 2u);
  EXPECT_EQ(hist.back().at("val_ema_by_t").size(), static_cast<size_t>(cfg.val_timesteps));
}

TEST(TrainCrops, BodyPartMixingTakesTheOtherPartsFromADonor) {
  TrainingSet ts = synthetic_set(6, 2, 60, 80, 11);
  // Captions of clip 0 name only the right arm; the others keep all parts.
  const stmc::BodyPartSet arm = stmc::body_part_bit(stmc::BodyPart::kRightArm);
  for (auto& cap : ts.train[0].captions) cap.parts = arm;
  TrainConfig cfg = tiny_config();
  cfg.drop_cond = 0.0;
  // Off (the default): never a donor.
  {
    CropSampler off(cfg);
    Rng a(5);
    for (int i = 0; i < 50; ++i) EXPECT_EQ(off.sample(a, ts.train, 0).donor_clip, -1);
  }
  cfg.mix_parts = 1.0;
  CropSampler s(cfg);
  Rng rng(9);
  int donors = 0;
  for (int i = 0; i < 200; ++i) {
    const CropSpec c = s.sample(rng, ts.train, 0);
    if (c.donor_clip < 0) continue;
    ++donors;
    ASSERT_NE(c.donor_clip, 0);
    ASSERT_EQ(c.keep_parts, arm);
    ASSERT_LE(c.donor_start + c.length, ts.train[static_cast<size_t>(c.donor_clip)].n_frames);
    // The batch: right-arm features from clip 0, every other feature from the donor.
    const TrainBatch b = make_batch(ts, ts.train, {c}, text_stats(ts), 8);
    const std::vector<int> arm_dims =
        stmc::motion::body_part_feature_indices(stmc::BodyPart::kRightArm);
    std::vector<bool> is_arm(kNumFeatures, false);
    for (int d : arm_dims) is_arm[static_cast<size_t>(d)] = true;
    const auto x = b.x0.accessor<float, 3>();
    for (int f = 0; f < c.length; f += 7)
      for (int d = 0; d < kNumFeatures; ++d) {
        const TrainClip& src = is_arm[static_cast<size_t>(d)]
                                   ? ts.train[0]
                                   : ts.train[static_cast<size_t>(c.donor_clip)];
        const int start = is_arm[static_cast<size_t>(d)] ? c.start : c.donor_start;
        ASSERT_EQ(x[0][f][d], ts.frame(src.offset + start + f)[d]) << "frame " << f << " dim " << d;
      }
  }
  EXPECT_GT(donors, 150) << "a donor is found unless it is the clip itself or too short";
  // Captions about every part are never mixed.
  for (int i = 0; i < 100; ++i) EXPECT_EQ(s.sample(rng, ts.train, 1).donor_clip, -1);
}

TEST(TrainCrops, DonorsComeFromTheNamedActions) {
  EXPECT_TRUE(stmc::train::action_key_has("walk", {"walk"}));
  EXPECT_TRUE(stmc::train::action_key_has("raise (left)+walk_turn (right)", {"walk_turn"}));
  EXPECT_FALSE(stmc::train::action_key_has("walk_turn (left)", {"walk"}));
  EXPECT_FALSE(stmc::train::action_key_has("", {"walk"}));
  TrainingSet ts = synthetic_set(8, 2, 60, 80, 11);
  const stmc::BodyPartSet arm = stmc::body_part_bit(stmc::BodyPart::kLeftArm);
  for (auto& cap : ts.train[0].captions) cap.parts = arm;
  ts.train[0].action_key = "raise (left)";
  for (size_t i = 1; i < ts.train.size(); ++i)
    ts.train[i].action_key = i % 3 ? "wave (right)" : "walk";
  TrainConfig cfg = tiny_config();
  cfg.drop_cond = 0.0;
  cfg.mix_parts = 1.0;
  cfg.mix_donor_actions = {"walk", "run"};
  cfg.mix_donor_share = 1.0;
  CropSampler s(cfg);
  s.prepare_donors(ts.train);
  Rng rng(3);
  int donors = 0;
  for (int i = 0; i < 200; ++i) {
    const CropSpec c = s.sample(rng, ts.train, 0);
    if (c.donor_clip < 0) continue;
    ++donors;
    EXPECT_EQ(ts.train[static_cast<size_t>(c.donor_clip)].action_key, "walk");
    EXPECT_EQ(c.keep_parts, arm);
  }
  EXPECT_GT(donors, 150);
  // Share 0.5: donors from both the pool and the rest.
  cfg.mix_donor_share = 0.5;
  CropSampler half(cfg);
  half.prepare_donors(ts.train);
  int walk = 0, other = 0;
  for (int i = 0; i < 400; ++i) {
    const CropSpec c = half.sample(rng, ts.train, 0);
    if (c.donor_clip < 0) continue;
    (ts.train[static_cast<size_t>(c.donor_clip)].action_key == "walk" ? walk : other)++;
  }
  EXPECT_GT(other, 60);
  EXPECT_GT(walk, other) << "half the donors from the pool, and some of the rest are walks too";
  // No clip with the named actions, and a share without actions: clear errors.
  cfg.mix_donor_actions = {"swim"};
  CropSampler none(cfg);
  EXPECT_NE(error_of([&] { none.prepare_donors(ts.train); }).find("swim"), std::string::npos);
  TrainConfig bad = tiny_config();
  bad.mix_donor_share = 0.5;
  EXPECT_NE(error_of([&] { bad.validate("cfg"); }).find("data.mix_donor_actions"),
            std::string::npos);
  // The config reads and writes the fields, and an old config's JSON has none of them.
  EXPECT_FALSE(tiny_config().to_json().at("data").contains("mix_donor_actions"));
  nlohmann::json j = tiny_config().to_json();
  j["data"]["mix_donor_actions"] = {"walk"};
  j["data"]["mix_donor_share"] = 0.25;
  const TrainConfig back = TrainConfig::from_json(j, "j");
  EXPECT_EQ(back.mix_donor_actions, std::vector<std::string>{"walk"});
  EXPECT_EQ(back.mix_donor_share, 0.25);
  j["data"]["mix_donor_actions"] = "walk";
  EXPECT_NE(error_of([&] { TrainConfig::from_json(j, "j"); }).find("list of strings"),
            std::string::npos);
}
