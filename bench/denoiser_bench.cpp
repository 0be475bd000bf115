// Denoiser forward-pass benchmark (not a test): time per forward for MTT-like crop batches,
// achieved GFLOP/s against this machine's sgemm rate (torch::mm), per thread count.
//
//   unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE   # the sandbox exports them; they skew BLAS
//   build/bench/denoiser_bench [--reps N] [--threads 1,2] [--small-only] [--no-malloc-tuning]
//                              [--profile PREFIX]   (operator trace per case: PREFIX.K.json)
//                              [--precision fp32,bf16]   (the model's GEMMs; each, same run)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <torch/csrc/autograd/profiler_legacy.h>

#include "bench_common.h"
#include "core/malloc_tuning.h"
#include "engine/torch_runtime.h"
#include "model/mdm_denoiser.h"

namespace {

using stmc::bench::median_time;
using stmc::bench::sgemm_gflops;

// FLOPs of one forward (multiply-adds x 2) on the packed valid tokens, as the model runs it;
// `padded` counts what a padded batch of B x max length would cost instead.
double forward_flops(const stmc::model::MdmConfig& c, const std::vector<int64_t>& seq_tokens,
                     const std::vector<int64_t>& frames, bool padded) {
  const double d = c.latent_dim, ff = c.ff_size;
  double m = 0, attn = 0, nf = 0;
  int64_t n_max = 0, f_max = 0;
  for (auto n : seq_tokens) n_max = std::max(n_max, n);
  for (auto f : frames) f_max = std::max(f_max, f);
  for (size_t i = 0; i < seq_tokens.size(); ++i) {
    const double n = padded ? n_max : seq_tokens[i];
    m += n;
    attn += 2.0 * 2.0 * n * n * d;  // QKᵀ and PV
    nf += padded ? f_max : frames[i];
  }
  const double per_token_layer = 2.0 * (4.0 * d * d + 2.0 * d * ff);
  const double layers = c.num_layers * (m * per_token_layer + attn);
  const double embed = 2.0 * nf * c.nfeats * d * 2.0;  // skel_embedding + to_skel_layer
  return layers + embed;
}

struct Case {
  const char* name;
  stmc::model::MdmConfig config;
};

}  // namespace

int main(int argc, char** argv) {
  int reps = 5;
  std::vector<int> threads = {1, 2};
  bool small_only = false, no_malloc_tuning = false;
  std::string profile;  // chrome://tracing file of 3 forwards per case (operator times)
  std::vector<std::string> precisions = {"fp32"};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--small-only"))
      small_only = true;
    else if (!std::strcmp(argv[i], "--no-malloc-tuning"))
      no_malloc_tuning = true;
    else if (!std::strcmp(argv[i], "--profile") && i + 1 < argc)
      profile = argv[++i];
    else if (!std::strcmp(argv[i], "--precision") && i + 1 < argc) {
      if (!stmc::bench::parse_precisions(argv[++i], &precisions)) return 2;
    } else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      threads.clear();
      for (char* s = std::strtok(argv[++i], ","); s; s = std::strtok(nullptr, ","))
        threads.push_back(std::atoi(s));
    } else {
      std::fprintf(stderr,
                   "usage: %s [--reps N] [--threads 1,2] [--small-only] [--no-malloc-tuning] "
                   "[--profile TRACE.json] [--precision fp32,bf16]\n",
                   argv[0]);
      return 2;
    }
  }
  stmc::bench::warn_if_openblas_env();

  if (!no_malloc_tuning) stmc::core::tune_malloc();
  stmc::model::MdmConfig full;  // the released model: 512/8/8/2048
  stmc::model::MdmConfig small;
  small.latent_dim = 128, small.num_layers = 3, small.num_heads = 8, small.ff_size = 256;
  std::vector<Case> cases;
  if (!small_only) cases.push_back({"full 512/8L/8H/2048", full});
  cases.push_back({"small 128/3L/8H/256", small});

  // An MTT-like step: 3 text crops (extended) + 3 transition crops, cond and uncond batched.
  const std::vector<int64_t> crop_frames = {177, 128, 99, 10, 10, 10};
  std::vector<int64_t> frames;
  for (int pass = 0; pass < 2; ++pass)
    frames.insert(frames.end(), crop_frames.begin(), crop_frames.end());
  const int64_t b = static_cast<int64_t>(frames.size()), l = 177;

  for (int nt : threads) {
    stmc::engine::configure_torch_threads(nt);
    torch::NoGradGuard no_grad;
    const double sq = sgemm_gflops(1024, 1024, 1024, reps);
    const double shaped = sgemm_gflops(868, 512, 2048, reps);
    std::printf(
        "threads %d (libtorch %d, OpenBLAS %d): sgemm 1024^3 %.1f GFLOP/s, "
        "[868x512]x[512x2048] %.1f GFLOP/s\n",
        nt, at::get_num_threads(), stmc::engine::blas_threads(), sq, shaped);
    for (const auto& c : cases) {
      auto model = stmc::model::MdmModel::random(c.config, 1234);
      torch::manual_seed(1);
      stmc::sampler::DenoiserInput in{torch::zeros({b, l, stmc::motion::smplrifke::kNumFeats}),
                                      torch::zeros({b, l}, torch::kBool),
                                      torch::full({b}, 50, torch::kInt64),
                                      torch::randn({b, 1, 512}), torch::ones({b, 1}, torch::kBool)};
      std::vector<int64_t> tokens;
      for (int64_t i = 0; i < b; ++i) {
        in.x[i].narrow(0, 0, frames[i]).normal_();
        in.mask[i].narrow(0, 0, frames[i]).fill_(true);
        tokens.push_back(c.config.n_info_tokens() + frames[i]);
      }
      const bool fast_on = stmc::model::fast_path_enabled();
      stmc::model::set_fast_path(false);  // the torch path, both attentions
      stmc::model::set_blas_attention(false);
      const double t_torch_attn = median_time(reps, [&] { model->forward(in); });
      stmc::model::set_blas_attention(true);
      const double t = median_time(reps, [&] { model->forward(in); });
      std::printf(
          "  %-20s torch path, attention in place on BLAS (%s): %.1f ms/forward; torch bmm: "
          "%.1f ms\n",
          c.name, stmc::model::blas_attention_available() ? "on" : "unavailable", t * 1e3,
          t_torch_attn * 1e3);
      if (fast_on) {
        // The dispatch-free path (model/mdm_fast.h) and the torch path, alternating per rep.
        const torch::Tensor y_torch = model->forward(in);
        stmc::model::set_fast_path(true);
        const torch::Tensor y_fast = model->forward(in);  // warm-up: repack, scratch
        std::vector<double> tf, tt;
        for (int r = 0; r < reps; ++r) {
          stmc::model::set_fast_path(true);
          tf.push_back(median_time(1, [&] { model->forward(in); }));
          stmc::model::set_fast_path(false);
          tt.push_back(median_time(1, [&] { model->forward(in); }));
        }
        std::sort(tf.begin(), tf.end());
        std::sort(tt.begin(), tt.end());
        const double tfm = tf[tf.size() / 2], ttm = tt[tt.size() / 2];
        const double fl = forward_flops(c.config, tokens, frames, false);
        std::printf(
            "  %-20s fast path: %.2f ms/forward (%.1f GFLOP/s, %.0f%% of sgemm) against the torch "
            "path %.2f ms (%.0f%%), alternating, %d reps: x%.2f; max |fast - torch| %.2e\n",
            c.name, tfm * 1e3, fl / tfm / 1e9, 100.0 * fl / tfm / 1e9 / sq, ttm * 1e3,
            100.0 * fl / ttm / 1e9 / sq, reps, ttm / tfm,
            (y_fast - y_torch).abs().max().item<double>());
      }
      stmc::model::set_fast_path(fast_on);
      // The other precisions (bf16 GEMMs), timed in turn with fp32 again, and the x0 error.
      const torch::Tensor y32 = model->forward(in);
      for (const std::string& p : precisions) {
        if (p != "bf16") continue;
        model->set_bf16(true);
        const torch::Tensor y = model->forward(in);  // warm-up: oneDNN's primitives
        std::vector<double> tp, t32;
        for (int r = 0; r < reps; ++r) {
          model->set_bf16(true);
          tp.push_back(median_time(1, [&] { model->forward(in); }));
          model->set_bf16(false);
          t32.push_back(median_time(1, [&] { model->forward(in); }));
        }
        std::sort(tp.begin(), tp.end());
        std::sort(t32.begin(), t32.end());
        const double tm = tp[tp.size() / 2], t32m = t32[t32.size() / 2];
        const double rel = ((y - y32).norm() / y32.norm()).item<double>();
        std::printf(
            "  %-20s %s GEMMs: %.1f ms/forward against fp32 %.1f ms (alternating, %d reps): "
            "x%.2f; x0 relative error %.2e\n",
            c.name, p.c_str(), tm * 1e3, t32m * 1e3, reps, t32m / tm, rel);
        model->set_bf16(false);
      }
      if (!profile.empty()) {
        const std::string path = profile + "." + std::to_string(&c - cases.data()) + ".json";
        {
          torch::autograd::profiler::RecordProfile rp(path);
          for (int k = 0; k < 3; ++k) model->forward(in);
        }
        std::printf("  %-20s profile of 3 forwards: %s\n", c.name, path.c_str());
      }
      const double flops = forward_flops(c.config, tokens, frames, false);
      const double padded = forward_flops(c.config, tokens, frames, true);
      // Breakdown: the per-token GEMMs alone (QKV, out-proj, FF1, FF2 per layer) on the packed
      // [M, D] tokens; the rest of the forward is attention, norms, GELU and packing.
      int64_t m_tok = 0;
      for (auto n : tokens) m_tok += n;
      const int64_t d = c.config.latent_dim, ffs = c.config.ff_size;
      const torch::Tensor h = torch::randn({m_tok, d}), wq = torch::randn({3 * d, d}),
                          wo = torch::randn({d, d}), w1 = torch::randn({ffs, d}),
                          w2 = torch::randn({d, ffs}), bq = torch::randn({3 * d}),
                          bd = torch::randn({d}), bf = torch::randn({ffs});
      const double t_gemm = median_time(reps, [&] {
        for (int k = 0; k < c.config.num_layers; ++k) {
          auto qkv = torch::addmm(bq, h, wq.t());
          auto o = torch::addmm(bd, qkv.narrow(1, 0, d), wo.t());
          auto f = torch::addmm(bf, o, w1.t());
          auto y = torch::addmm(bd, f, w2.t());
        }
      });
      const torch::Tensor big = torch::randn({m_tok, ffs}), ln_w = torch::ones({d}),
                          ln_b = torch::zeros({d});
      const double t_gelu = median_time(reps, [&] {
        for (int k = 0; k < c.config.num_layers; ++k) torch::gelu(big);
      });
      const double t_ln = median_time(reps, [&] {
        for (int k = 0; k < 2 * c.config.num_layers; ++k) torch::layer_norm(h, {d}, ln_w, ln_b);
      });
      std::printf("  %-20s parts: gelu %.1f ms, layer norms %.1f ms\n", c.name, t_gelu * 1e3,
                  t_ln * 1e3);
      const double gemm_flops = c.config.num_layers * 2.0 * m_tok * (4.0 * d * d + 2.0 * d * ffs);
      std::printf("  %-20s GEMMs alone: %.1f ms (%.1f GFLOP/s), rest of the forward %.1f ms\n",
                  c.name, t_gemm * 1e3, gemm_flops / t_gemm / 1e9, (t - t_gemm) * 1e3);
      std::printf(
          "  %-20s B=%lld crops %s: %.1f ms/forward, %.2f GFLOP -> %.1f GFLOP/s "
          "(%.0f%% of sgemm 1024^3); padded batch would be %.2f GFLOP (x%.2f)\n",
          c.name, static_cast<long long>(b), "[177,128,99,10,10,10]x2", t * 1e3, flops / 1e9,
          flops / t / 1e9, 100.0 * flops / t / 1e9 / sq, padded / 1e9, padded / flops);
    }
  }
  return 0;
}
