// The dispatch-free float32 forward (model/mdm_fast.h) against the torch path of the same
// MdmDenoiserImpl::forward: random models of several sizes (registers, masked text tokens,
// padded and holed frame masks, elements of equal and different lengths, an element without
// frames), the shipped model on an MTT-like batch, repacking after a weight change, and a short
// generation with the shipped model through the engine. Tolerance: max |fast − torch| ≤ 1e-5
// on every denoiser output; the generation's joints within 1e-4 m.
#include "model/mdm_fast.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "stmc/engine.h"
#include "test_support.h"

using stmc::model::MdmConfig;
using stmc::model::MdmModel;
using stmc::sampler::DenoiserInput;

namespace {

constexpr double kTol = 1e-5;

// Switches the fast path for one scope (it is on by default).
struct FastPath {
  explicit FastPath(bool on) : before(stmc::model::fast_path_enabled()) {
    stmc::model::set_fast_path(on);
  }
  ~FastPath() { stmc::model::set_fast_path(before); }
  bool before;
};

// A batch of b elements with `frames[i]` valid frames each (padded to the longest), `texts[i]`
// valid text tokens of k, random steps; `hole` clears one frame inside element 0.
DenoiserInput batch(const MdmConfig& c, const std::vector<int64_t>& frames,
                    const std::vector<int64_t>& texts, int64_t k, uint64_t seed, bool hole) {
  torch::manual_seed(seed);
  const int64_t b = static_cast<int64_t>(frames.size());
  int64_t l = 1;
  for (const int64_t f : frames) l = std::max(l, f);
  DenoiserInput in{torch::randn({b, l, c.nfeats}), torch::zeros({b, l}, torch::kBool),
                   torch::randint(0, 100, {b}, torch::kInt64), torch::randn({b, k, c.tx_dim}),
                   torch::zeros({b, k}, torch::kBool)};
  for (int64_t i = 0; i < b; ++i) {
    in.mask[i].narrow(0, 0, frames[i]).fill_(true);
    in.tx_mask[i].narrow(0, 0, texts[i]).fill_(true);
  }
  if (hole && frames[0] > 3) in.mask[0][frames[0] / 2] = false;
  return in;
}

double compare(MdmModel& m, const DenoiserInput& in, const std::string& what) {
  torch::Tensor ref, out;
  {
    FastPath off(false);
    ref = m.forward(in);
  }
  {
    FastPath on(true);
    out = m.forward(in);
    const torch::Tensor again = m.forward(in);  // reused scratch: the same bits
    EXPECT_TRUE(torch::equal(out, again)) << what;
  }
  EXPECT_EQ(out.sizes(), ref.sizes()) << what;
  const double err = (out - ref).abs().max().item<double>();
  EXPECT_LE(err, kTol) << what;
  EXPECT_GT(ref.abs().max().item<double>(), 0.1) << what;
  // Padded frames are zero on both paths.
  EXPECT_EQ((out * in.mask.logical_not().unsqueeze(-1)).abs().max().item<double>(), 0.0) << what;
  std::printf("[ fast    ] %s: max |fast - torch| %.2e (max |out| %.2f)\n", what.c_str(), err,
              ref.abs().max().item<double>());
  return err;
}

// The shipped model, and an MTT-like STMC step for it: 3 text crops and 3 transition crops,
// cond and uncond (B = 12).
std::unique_ptr<MdmModel> shipped_model() {
  const auto file =
      stmc::model::ModelFile::load(stmc::test::source_dir() + "/models/stmc-small.safetensors");
  return MdmModel::from_model_file(file, "stmc-small");
}

DenoiserInput mtt_like_step(const MdmConfig& c, uint64_t seed, bool hole) {
  std::vector<int64_t> frames = {177, 128, 99, 10, 10, 10}, texts = {4, 6, 3, 0, 0, 0};
  for (int i = 0; i < 6; ++i) frames.push_back(frames[i]), texts.push_back(0);
  return batch(c, frames, texts, c.n_text_tokens, seed, hole);
}

}  // namespace

TEST(MdmFast, EqualsTorchPathOnRandomModels) {
  if (!stmc::model::fast_path_enabled()) GTEST_SKIP() << "no sgemm_ or STMC_NO_FAST_PATH=1";
  struct Arch {
    int d, layers, heads, ff, k, regs;
  };
  // The tiny test model, a mid one with registers, and the shipped model's shape.
  for (const Arch& a : {Arch{32, 1, 4, 48, 1, 0}, Arch{48, 2, 4, 96, 3, 2},
                        Arch{128, 4, 4, 512, 24, 2}, Arch{64, 3, 8, 128, 5, 1}}) {
    MdmConfig c;
    c.latent_dim = a.d, c.num_layers = a.layers, c.num_heads = a.heads, c.ff_size = a.ff;
    c.n_text_tokens = a.k, c.nb_registers = a.regs;
    auto m = MdmModel::random(c, 11 + a.d);
    const std::string name = "d" + std::to_string(a.d) + " L" + std::to_string(a.layers) + " H" +
                             std::to_string(a.heads) + " R" + std::to_string(a.regs);
    compare(*m, batch(c, {37}, {a.k}, a.k, 1, false), name + " one element");
    // Equal lengths consecutive (0, 1) and apart (2, 4), masked text tokens, a holed mask.
    compare(*m, batch(c, {20, 20, 13, 7, 13}, {a.k, 0, a.k, 1, a.k}, a.k, 2, true),
            name + " five elements");
    // An element without frames, and one of a single frame.
    compare(*m, batch(c, {0, 1, 61, 16}, {1, a.k, a.k, 0}, a.k, 3, false),
            name + " empty and single-frame elements");
  }
}

TEST(MdmFast, EqualsTorchPathOnShippedModel) {
  if (!stmc::model::fast_path_enabled()) GTEST_SKIP() << "no sgemm_ or STMC_NO_FAST_PATH=1";
  auto m = shipped_model();
  const MdmConfig& c = m->config();
  const int64_t k = c.n_text_tokens;
  compare(*m, mtt_like_step(c, 4, false), "stmc-small MTT-like B=12");
  compare(*m, batch(c, {140, 140, 41, 41}, {3, 0, 5, 0}, k, 5, true), "stmc-small walk+wave-like");
}

TEST(MdmFast, RepacksAfterAWeightChange) {
  if (!stmc::model::fast_path_enabled()) GTEST_SKIP() << "no sgemm_ or STMC_NO_FAST_PATH=1";
  MdmConfig c;
  c.latent_dim = 32, c.num_layers = 2, c.num_heads = 4, c.ff_size = 64, c.n_text_tokens = 2;
  auto m = MdmModel::random(c, 5);
  const DenoiserInput in = batch(c, {12, 9}, {2, 1}, 2, 6, false);
  FastPath on(true);
  const torch::Tensor before = m->forward(in);
  {
    torch::NoGradGuard no_grad;
    for (auto& p : m->module()->parameters()) p.mul_(1.01);
  }
  const torch::Tensor after = m->forward(in);
  EXPECT_GT((after - before).abs().max().item<double>(), 1e-3);
  compare(*m, in, "after a weight change");
}

TEST(MdmFast, ShortGenerationMatchesTorchPath) {
  // 10 DDIM steps of the README's 2-prompt walk + wave timeline with the shipped model.
  if (!stmc::model::fast_path_enabled()) GTEST_SKIP() << "no sgemm_ or STMC_NO_FAST_PATH=1";
  stmc::Engine engine =
      stmc::Engine::load(stmc::test::source_dir() + "/models/stmc-small.safetensors");
  const stmc::Timeline tl = stmc::parse_timelines(
                                "walking forward # 0.0 # 7.0 # legs\n"
                                "wave the right hand # 3.0 # 5.0 # right arm\n",
                                "walk_wave.txt")
                                .at(0);
  stmc::GenerateOptions o;
  o.sampler = stmc::SamplerKind::kDdim;
  o.steps = 10;
  o.seed = 7;
  o.cleanup = false;
  stmc::Motion ref, out;
  {
    FastPath off(false);
    ref = engine.generate(tl, o);
  }
  {
    FastPath on(true);
    out = engine.generate(tl, o);
  }
  ASSERT_EQ(ref.joints.size(), out.joints.size());
  ASSERT_GT(ref.joints.size(), 0u);
  double err = 0, err_pose = 0;
  for (size_t i = 0; i < ref.joints.size(); ++i)
    err = std::max(err, std::abs(ref.joints[i] - out.joints[i]));
  for (size_t i = 0; i < ref.poses.size(); ++i)
    err_pose = std::max(err_pose, std::abs(ref.poses[i] - out.poses[i]));
  std::printf("[ fast    ] walk + wave, 10 DDIM steps: max |joints diff| %.2e m, poses %.2e rad\n",
              err, err_pose);
  EXPECT_LE(err, 1e-4);
  EXPECT_LE(err_pose, 1e-3);
}

TEST(MdmFast, ThreadCountDoesNotChangeTheOutput) {
  // --threads N splits the elements over core::ForkJoinPool (each thread the whole network on
  // its elements, single-threaded BLAS). Elements are independent, so only the GEMMs differ:
  // OpenBLAS picks its kernels (small-matrix ones among them) by the matrix sizes, which the
  // split changes, so a few ulps move (measured 1.4e-6 to 1.5e-6 of max |out| ~3). Bound: the
  // fast path's 1e-5, every thread count against 1 thread, and each count repeatable bit for bit.
  if (!stmc::model::fast_path_enabled()) GTEST_SKIP() << "no sgemm_ or STMC_NO_FAST_PATH=1";
  auto m = shipped_model();
  const MdmConfig& c = m->config();
  const int64_t k = c.n_text_tokens;
  const DenoiserInput in = mtt_like_step(c, 9, true);
  FastPath on(true);
  const int before = at::get_num_threads();
  at::set_num_threads(1);
  const torch::Tensor ref = m->forward(in);
  for (int threads : {2, 3, 5, 16}) {  // 16: more threads than elements with real work
    at::set_num_threads(threads);
    const torch::Tensor out = m->forward(in);
    const torch::Tensor again = m->forward(in);
    const double err = (out - ref).abs().max().item<double>();
    std::printf("[ fast    ] %d threads: max |diff| against 1 thread %.2e\n", threads, err);
    EXPECT_LE(err, kTol) << threads << " threads";
    EXPECT_TRUE(torch::equal(out, again)) << threads << " threads, twice";
  }
  // A batch of one element and an empty batch stay on the caller's thread.
  at::set_num_threads(4);
  const DenoiserInput one = batch(c, {50}, {3}, k, 10, false);
  const torch::Tensor one_out = m->forward(one);
  at::set_num_threads(1);
  EXPECT_TRUE(torch::equal(one_out, m->forward(one)));
  at::set_num_threads(before);
}
