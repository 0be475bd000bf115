// Sampler benchmark (not a test, issue 3 item 7): the whole DDPM sampler (sample_timelines) on MTT
// timelines, per mode (STMC, SINC) and crop-grouping policy (kByLength against kSingleBatch, the
// reference's one padded batch). Reports time per denoising step and per timeline (T = 100 steps),
// achieved GFLOP/s against torch::mm in the same run, the STMC/SINC time ratio and the padded-frame
// waste. Weights are random (MdmModel::random), text tokens are 1 random 512-d embedding per text;
// or, with --model FILE, a real model file with its own text encoder (the shipped default model:
// GloVe word tokens, "" = no tokens), which is what `stmc generate` runs.
//
//   unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE   # the sandbox exports them; they skew BLAS
//   build/bench/sampler_bench [--timelines N] [--steps S] [--threads 1,2] [--small-only]
//                             [--full-only] [--small-timelines N] [--small-steps S]
//                             [--model FILE]   (instead of the random models; N, S of --small-*)
//                             [--precision fp32,bf16]   (each, interleaved per timeline;
//                                                        fp32-torch: fp32 without the fast path)
//                             [--stmc-only]    (the STMC by-length variant only)
//
// With --steps S < 100 only the first S steps run (the loop is cancelled after S); the time per
// step is the median over steps 2..S (step 1 also builds the crop packing) and the time per
// timeline is extrapolated as setup + first step + 99 × median step.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench_common.h"
#include "core/malloc_tuning.h"
#include "engine/torch_runtime.h"
#include "model/glove_text_encoder.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "sampler/timeline_sampler.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"
#include "stmc/timeline.h"

namespace {

using stmc::bench::Clock;
using stmc::bench::seconds_since;

double sgemm_gflops(int64_t n, int reps) {
  return stmc::bench::sgemm_gflops(n, n, n, reps);
}

// Wraps the model and counts the FLOPs of every forward as bench/denoiser_bench.cpp does:
// 2 × multiply-adds of the encoder layers on the tokens the model processes (it packs the valid
// tokens: time token + valid text tokens + registers + valid frames per row), attention per row,
// plus the motion in/out projections on valid frames.
class CountingDenoiser : public stmc::sampler::Denoiser {
 public:
  CountingDenoiser(stmc::model::MdmModel& model, const stmc::model::MdmConfig& c)
      : model_(model), c_(c) {}
  torch::Tensor forward(const stmc::sampler::DenoiserInput& in) override {
    const torch::Tensor frames = in.mask.sum(1).to(torch::kInt64).contiguous();    // [B]
    const torch::Tensor words = in.tx_mask.sum(1).to(torch::kInt64).contiguous();  // [B]
    const double d = c_.latent_dim, ff = c_.ff_size;
    const double per_token_layer = 2.0 * (4.0 * d * d + 2.0 * d * ff);
    const int64_t* f = frames.data_ptr<int64_t>();
    const int64_t* w = words.data_ptr<int64_t>();
    const int64_t other_info = c_.n_info_tokens() - in.tx_mask.size(1);  // time + registers
    for (int64_t b = 0; b < frames.size(0); ++b) {
      const double n = static_cast<double>(other_info + w[b] + f[b]);
      flops_ += c_.num_layers * (n * per_token_layer + 2.0 * 2.0 * n * n * d);
      flops_ += 2.0 * static_cast<double>(f[b]) * c_.nfeats * d * 2.0;
    }
    ++forwards_;
    const auto t0 = Clock::now();
    torch::Tensor y = model_.forward(in);
    forward_s_ += seconds_since(t0);
    return y;
  }
  int n_features() const override { return model_.n_features(); }
  double flops_ = 0;
  double forward_s_ = 0;  // wall time inside the model's forward
  long long forwards_ = 0;

 private:
  stmc::model::MdmModel& model_;
  stmc::model::MdmConfig c_;
};

struct RunResult {
  double setup_first_s = 0;  // from the call to the end of step 1
  double step_s = 0;         // median of steps 2..S
  double timeline_s = 0;     // extrapolated to T steps
  double flops_per_step = 0;
  double forward_share = 0;  // share of the run's wall time spent in the denoiser forwards
  stmc::sampler::GroupingStats batching;
};

struct Bench {
  stmc::model::MdmModel* model = nullptr;
  stmc::model::MdmConfig config;
  stmc::sampler::NoiseSchedule schedule = stmc::sampler::NoiseSchedule::cosine(100);
  torch::Tensor table;                                // [n_texts, 512] random raw embeddings
  const stmc::model::TextEncoder* encoder = nullptr;  // a model file's own (then no table)
  std::map<std::string, int64_t> text_index;
  int steps = 5;
};

// Random text tokens: each distinct text (the empty one included) gets its own row of `table`.
torch::Tensor text_tokens(Bench& b, const std::vector<std::string>& texts) {
  std::vector<int64_t> idx;
  for (const auto& t : texts) {
    auto it = b.text_index.find(t);
    if (it == b.text_index.end()) throw stmc::Error(stmc::ErrorCode::kInternal, "text " + t);
    idx.push_back(it->second);
  }
  return b.table.index_select(0, torch::tensor(idx)).unsqueeze(1);  // [N, 1, 512]
}

RunResult run_one(Bench& b, const stmc::Plan& plan, stmc::sampler::SamplingMode mode,
                  stmc::sampler::GroupingPolicy policy) {
  const int64_t n = static_cast<int64_t>(plan.texts.size());
  stmc::sampler::CropTexts texts;
  if (b.encoder != nullptr) {  // as the engine does
    const auto cond = b.encoder->encode(plan.texts);
    const auto uncond = b.encoder->encode(std::vector<std::string>(n, ""));
    texts.tx = b.model->normalize_text(cond.tokens, cond.mask);
    texts.tx_mask = cond.mask;
    texts.tx_uncond = b.model->normalize_text(uncond.tokens, uncond.mask);
    texts.tx_uncond_mask = uncond.mask;
  } else {
    const torch::Tensor mask = torch::ones({n, 1}, torch::kBool);
    texts.tx = b.model->normalize_text(text_tokens(b, plan.texts), mask);
    texts.tx_mask = mask;
    texts.tx_uncond =
        b.model->normalize_text(text_tokens(b, std::vector<std::string>(n, "")), mask);
    texts.tx_uncond_mask = mask;
  }
  for (const auto& t : plan.texts) texts.cond_is_uncond.push_back(t.empty());

  CountingDenoiser counting(*b.model, b.config);
  auto noise = stmc::sampler::make_noise_source(stmc::sampler::NoiseKind::kGaussian, 1);
  stmc::sampler::SamplerOptions so;
  so.mode = mode;
  so.grouping.policy = policy;
  std::atomic<bool> cancel{false};
  std::vector<double> marks;
  const auto t0 = Clock::now();
  so.hooks.cancel = &cancel;
  so.hooks.progress = [&](int step, int) {
    marks.push_back(seconds_since(t0));
    if (step >= b.steps) cancel = true;
  };
  RunResult r;
  try {
    const auto res =
        stmc::sampler::sample_timelines(counting, b.schedule, {plan}, texts,
                                        stmc::sampler::smplrifke_body_part_features(), *noise, so);
    r.batching = res.batching;
  } catch (const stmc::Error& e) {
    if (e.code() != stmc::ErrorCode::kCancelled) throw;
  }
  const int done = static_cast<int>(marks.size());
  r.setup_first_s = marks.front();
  std::vector<double> dt;
  for (int i = 1; i < done; ++i) dt.push_back(marks[i] - marks[i - 1]);
  std::sort(dt.begin(), dt.end());
  r.step_s = dt.empty() ? r.setup_first_s : dt[dt.size() / 2];
  r.timeline_s = r.setup_first_s + (b.schedule.timesteps() - 1) * r.step_s;
  r.flops_per_step = counting.flops_ / done;
  r.forward_share = counting.forward_s_ / marks.back();
  if (r.batching.forwards == 0) {
    // Cancelled before the result: rebuild the step's grouping as GuidedDenoiser does.
    std::vector<int> lengths;
    for (const auto& s : plan.all_intervals) lengths.push_back(s.length());
    const bool cfg = so.guidance != 1.0;
    stmc::sampler::GroupingOptions g = so.grouping;
    r.batching = stmc::sampler::grouping_stats(
        stmc::sampler::group_rows(stmc::sampler::make_rows(lengths, cfg, texts.cond_is_uncond), g));
  }
  return r;
}

}  // namespace

// A precision's denoiser path with `threads` as the engine sets them (Engine::sample): the fp32
// fast forward on its own pool and libtorch on one thread; bf16 and the torch path on
// libtorch's threads.
void use_precision(stmc::model::MdmModel& model, const std::string& p, int threads) {
  model.set_bf16(p == "bf16");
  stmc::model::set_fast_path(p != "fp32-torch");
  const bool fast = p == "fp32" && stmc::model::fast_path_enabled();
  stmc::engine::configure_torch_threads(fast ? 1 : threads);
  stmc::model::set_fast_path_threads(fast ? threads : 0);
}

int main(int argc, char** argv) {
  int n_full = 5, n_small = 20, steps_full = 5, steps_small = 10;
  std::vector<int> threads = {1};
  bool small_only = false, full_only = false;
  std::string mtt = "../shared/golden/mtt/MTT.txt";
  std::string model_path;
  std::vector<std::string> precisions = {"fp32"};
  bool stmc_only = false;
  if (const char* g = std::getenv("STMC_GOLDEN_DIR")) mtt = std::string(g) + "/mtt/MTT.txt";
  for (int i = 1; i < argc; ++i) {
    static char zero[] = "0";
    auto next = [&] { return i + 1 < argc ? argv[++i] : zero; };
    if (!std::strcmp(argv[i], "--timelines"))
      n_full = std::atoi(next());
    else if (!std::strcmp(argv[i], "--steps"))
      steps_full = std::atoi(next());
    else if (!std::strcmp(argv[i], "--small-timelines"))
      n_small = std::atoi(next());
    else if (!std::strcmp(argv[i], "--small-steps"))
      steps_small = std::atoi(next());
    else if (!std::strcmp(argv[i], "--mtt"))
      mtt = next();
    else if (!std::strcmp(argv[i], "--model"))
      model_path = next();
    else if (!std::strcmp(argv[i], "--small-only"))
      small_only = true;
    else if (!std::strcmp(argv[i], "--full-only"))
      full_only = true;
    else if (!std::strcmp(argv[i], "--stmc-only"))
      stmc_only = true;
    else if (!std::strcmp(argv[i], "--precision")) {
      if (!stmc::bench::parse_precisions(next(), &precisions)) return 2;
    } else if (!std::strcmp(argv[i], "--threads")) {
      threads.clear();
      for (char* s = std::strtok(next(), ","); s; s = std::strtok(nullptr, ","))
        threads.push_back(std::atoi(s));
    } else {
      std::fprintf(stderr,
                   "usage: %s [--timelines N] [--steps S] [--small-timelines N] "
                   "[--small-steps S] [--threads 1,2] [--small-only] [--full-only] [--mtt FILE] "
                   "[--model FILE] [--precision fp32,bf16] [--stmc-only]\n",
                   argv[0]);
      return 2;
    }
  }
  stmc::bench::warn_if_openblas_env();
  stmc::core::tune_malloc();

  const std::vector<stmc::Timeline> all = stmc::read_timelines_file(mtt);
  struct Case {
    std::string name;
    stmc::model::MdmConfig config;
    int n_timelines, steps;
  };
  std::optional<stmc::model::ModelFile> file;
  std::unique_ptr<stmc::model::TextEncoder> encoder;
  if (!model_path.empty()) {
    try {
      file = stmc::model::ModelFile::load(model_path);
      encoder = stmc::model::embedded_text_encoder(*file, model_path);
    } catch (const stmc::Error& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
  }
  stmc::model::MdmConfig full, small;  // full: the released 512/8/8/2048
  small.latent_dim = 128, small.num_layers = 4, small.num_heads = 4, small.ff_size = 256;
  std::vector<Case> cases;
  if (file) {
    const auto& a = file->architecture;
    cases.push_back({model_path + " (" + std::to_string(a.latent_dim) + "/" +
                         std::to_string(a.num_layers) + "L/" + std::to_string(a.num_heads) + "H/" +
                         std::to_string(a.ff_size) + ", its own text encoder)",
                     a, n_small, steps_small});
  } else {
    if (!small_only) cases.push_back({"full 512/8L/8H/2048", full, n_full, steps_full});
    if (!full_only) cases.push_back({"small 128/4L/4H/256", small, n_small, steps_small});
  }

  for (int nt : threads) {
    stmc::engine::configure_torch_threads(nt);
    torch::NoGradGuard no_grad;
    const double sq = sgemm_gflops(1024, 5);
    std::printf("threads %d (libtorch %d, OpenBLAS %d): sgemm 1024^3 %.1f GFLOP/s\n", nt,
                at::get_num_threads(), stmc::engine::blas_threads(), sq);
    for (const auto& c : cases) {
      const int n = std::min<int>(c.n_timelines, static_cast<int>(all.size()));
      const std::vector<stmc::Timeline> tls(all.begin(), all.begin() + n);
      auto ties_a = stmc::make_tie_breaker(stmc::TieRule::kPython, 1234);
      auto ties_b = stmc::make_tie_breaker(stmc::TieRule::kPython, 1234);
      stmc::PlanOptions po_stmc = stmc::PlanOptions::stmc(), po_sinc = stmc::PlanOptions::sinc();
      po_stmc.enumerate_alternatives = po_sinc.enumerate_alternatives = false;
      const auto plans_stmc = stmc::build_plans(tls, po_stmc, *ties_a);
      const auto plans_sinc = stmc::build_plans(tls, po_sinc, *ties_b);

      auto model = file ? stmc::model::MdmModel::from_model_file(*file, model_path)
                        : stmc::model::MdmModel::random(c.config, 1234);
      Bench b;
      b.model = model.get();
      b.config = c.config;
      b.steps = std::min(c.steps, b.schedule.timesteps());
      if (encoder) {
        b.encoder = encoder.get();
      } else {
        b.text_index[""] = 0;
        for (const auto& p : plans_stmc)
          for (const auto& t : p.texts) b.text_index.emplace(t, b.text_index.size());
        torch::manual_seed(7);
        b.table = torch::randn({static_cast<int64_t>(b.text_index.size()), c.config.tx_dim});
      }

      // Warm-up (first allocations, OpenBLAS buffers): one short run, not timed.
      for (const std::string& p : precisions) {  // oneDNN's bf16 primitives too
        use_precision(*model, p, nt);
        Bench w = b;
        w.steps = 1;
        run_one(w, plans_stmc[0], stmc::sampler::SamplingMode::kStmc,
                stmc::sampler::GroupingPolicy::kByLength);
      }
      struct Variant {
        const char* name;
        stmc::sampler::SamplingMode mode;
        stmc::sampler::GroupingPolicy policy;
        const std::vector<stmc::Plan>* plans;
      };
      const Variant variants[] = {
          {"stmc  by-length", stmc::sampler::SamplingMode::kStmc,
           stmc::sampler::GroupingPolicy::kByLength, &plans_stmc},
          {"stmc  single   ", stmc::sampler::SamplingMode::kStmc,
           stmc::sampler::GroupingPolicy::kSingleBatch, &plans_stmc},
          {"sinc  by-length", stmc::sampler::SamplingMode::kSinc,
           stmc::sampler::GroupingPolicy::kByLength, &plans_sinc},
          {"sinc  single   ", stmc::sampler::SamplingMode::kSinc,
           stmc::sampler::GroupingPolicy::kSingleBatch, &plans_sinc},
      };
      std::printf("  %s: %d MTT timelines, %d of %d steps run per timeline\n", c.name.c_str(), n,
                  b.steps, b.schedule.timesteps());
      // Timelines outer, variants and precisions inner, so that load drifts hit them alike.
      const int n_v = stmc_only ? 1 : 4, n_p = static_cast<int>(precisions.size());
      const int n_vp = n_v * n_p;  // index p * n_v + v
      std::vector<double> step(n_vp), tl(n_vp), flops(n_vp), first(n_vp), fshare(n_vp);
      std::vector<long long> real(n_vp), padded(n_vp), fw(n_vp);
      for (int i = 0; i < n; ++i) {
        for (int v = 0; v < n_v; ++v) {
          for (int p = 0; p < n_p; ++p) {
            use_precision(*model, precisions[p], nt);
            const int k = p * n_v + v;
            const RunResult r =
                run_one(b, (*variants[v].plans)[i], variants[v].mode, variants[v].policy);
            step[k] += r.step_s, tl[k] += r.timeline_s, flops[k] += r.flops_per_step;
            first[k] += r.setup_first_s, fshare[k] += r.forward_share;
            real[k] += r.batching.real_frames, padded[k] += r.batching.padded_frames;
            fw[k] += r.batching.forwards;
          }
        }
      }
      for (int p = 0; p < n_p; ++p) {
        for (int v = 0; v < n_v; ++v) {
          const int k = p * n_v + v;
          const double waste = padded[k] > 0 ? double(padded[k] - real[k]) / padded[k] : 0.0;
          std::printf(
              "    %s %s: %7.1f ms/step (mean over timelines; first step %.1f ms), %6.2f "
              "s/timeline (100 steps), %.2f GFLOP/step -> %.1f GFLOP/s (%.0f%% of sgemm), %.0f%% "
              "of the time in forwards, %.2f forwards/step, padded-frame waste %.1f%% (%lld "
              "real, %lld padded frames/step summed)\n",
              variants[v].name, precisions[p].c_str(), 1e3 * step[k] / n, 1e3 * first[k] / n,
              tl[k] / n, flops[k] / n / 1e9, flops[k] / step[k] / 1e9,
              100.0 * flops[k] / step[k] / 1e9 / sq, 100.0 * fshare[k] / n, double(fw[k]) / n,
              100.0 * waste, real[k], padded[k]);
        }
      }
      std::fflush(stdout);
      for (int p = 0; p < n_p && n_v == 4; ++p) {
        const double* ts = &step[p * n_v];
        std::printf("    %s STMC/SINC time (by-length): %.3f; (single batch): %.3f\n",
                    precisions[p].c_str(), ts[0] / ts[2], ts[1] / ts[3]);
        std::printf("    %s single batch / by-length time: stmc %.3f, sinc %.3f\n",
                    precisions[p].c_str(), ts[1] / ts[0], ts[3] / ts[2]);
      }
      for (int p = 1; p < n_p; ++p)
        for (int v = 0; v < n_v; ++v)
          std::printf("    %s: %s / %s time per step: %.3f\n", variants[v].name,
                      precisions[0].c_str(), precisions[p].c_str(), step[v] / step[p * n_v + v]);
    }
  }
  return 0;
}
