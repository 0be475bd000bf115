// CLIP text tower benchmark (not a test): ms per text for the full ViT-B/32 text size (width
// 512, 8 heads, 12 layers, embed 512, vocab 49408, context 77; random weights made in-process)
// with and without the prefix cut (running positions 0..eot only), one text per call and all
// texts in one call. With --e2e also a full-size random MDM-SMPL + full-size random CLIP tower
// written into one model file: its size, Engine::load time, and one timeline generated end to
// end through the Engine (CLIP encodes the texts).
//
//   env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE build/bench/clip_text_bench [--reps N]
//       [--threads 1] [--tokens golden.json] [--e2e] [--bpe FILE] [--timeline FILE]
//       [--steps N] [--out DIR]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench_common.h"
#include "core/file_util.h"
#include "core/malloc_tuning.h"
#include "engine/torch_runtime.h"
#include "model/clip_text_encoder.h"
#include "model/mdm_denoiser.h"
#include "model/reference_converter.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/timeline.h"
#include "text/clip_tokenizer.h"

namespace {

using stmc::bench::Clock;
using stmc::bench::median_time;
using stmc::bench::seconds_since;

std::string golden(const std::string& rel) {
  const char* env = std::getenv("STMC_GOLDEN_DIR");
  return std::string(env && *env ? env : "../shared/golden") + "/" + rel;
}

// The golden MTT texts' real CLIP token ids (formats/golden.json), else synthetic rows.
torch::Tensor load_tokens(const std::string& path, int vocab) {
  std::vector<std::vector<int64_t>> rows;
  if (std::filesystem::exists(path)) {
    const auto j = nlohmann::json::parse(stmc::core::read_file(path));
    for (const auto& r : j["tokens"]) rows.push_back(r.get<std::vector<int64_t>>());
  } else {
    std::fprintf(stderr, "note: %s not found; synthetic texts of 5..20 BPE tokens\n", path.c_str());
    for (int i = 0; i < 61; ++i) {
      std::vector<int64_t> r(77, 0);
      const int n = 5 + i % 16;
      r[0] = vocab - 2;
      for (int k = 1; k <= n; ++k) r[k] = (i * 131 + k * 17) % (vocab - 2);
      r[n + 1] = vocab - 1;
      rows.push_back(r);
    }
  }
  torch::Tensor t = torch::empty({static_cast<int64_t>(rows.size()), 77}, torch::kInt64);
  for (size_t i = 0; i < rows.size(); ++i)
    std::memcpy(t[static_cast<int64_t>(i)].data_ptr<int64_t>(), rows[i].data(), 77 * 8);
  return t;
}

int run_e2e(const stmc::model::ClipTextTower& tower, const std::string& bpe,
            const std::string& timeline, int steps, const std::string& out_dir) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  const std::string path = out_dir + "/mdm-smpl-clip-random.safetensors";
  auto t0 = Clock::now();
  stmc::model::MdmConfig full;  // the released 512/8 layers/8 heads/2048, tx_dim 512 (spec §5)
  auto mdm = stmc::model::MdmModel::random(full, 7);
  stmc::model::ModelFile f = mdm->to_model_file();
  int64_t mdm_params = 0;
  for (const auto& n : f.tensors.names())
    if (n.rfind("denoiser.", 0) == 0) mdm_params += f.tensors.get(n).numel();
  f.source = "clip_text_bench: random full-size MDM-SMPL + random full-size CLIP text tower";
  const stmc::io::SafeTensors clip = tower.to_safetensors(stmc::model::kClipPrefix, true);
  for (const auto& n : clip.names()) f.tensors.add(n, clip.get(n));
  const auto tok = stmc::text::ClipTokenizer::from_gz_file(bpe);
  const std::string merges = stmc::model::clip_merges_for_model_file(tok);
  f.tensors.add(stmc::model::kClipBpeTensor,
                stmc::io::TensorData::from_u8({static_cast<int64_t>(merges.size())},
                                              {merges.begin(), merges.end()}));
  f.clip = tower.config();
  f.text_encoder.kind = stmc::model::kClipKind;
  f.text_encoder.n_tokens = 1;
  f.text_encoder.dim = tower.config().embed_dim;
  f.save(path);
  const double build_s = seconds_since(t0);
  const auto bytes = fs::file_size(path);
  std::printf(
      "model file %s: %.1f MB (%ld denoiser + %ld CLIP parameters, CLIP in F16), "
      "built and written in %.1f s\n",
      path.c_str(), bytes / 1e6, static_cast<long>(mdm_params),
      static_cast<long>(tower.parameter_count()), build_s);
  t0 = Clock::now();
  { const auto only_file = stmc::model::ModelFile::load(path); }
  std::printf("ModelFile::load alone (read + parse + validate, no tensors built): %.2f s\n",
              seconds_since(t0));
  t0 = Clock::now();
  stmc::Engine engine = stmc::Engine::load(path);
  const double load_s = seconds_since(t0);
  std::printf("Engine::load: %.2f s (parse + validate + denoiser + CLIP tower widened to F32)\n",
              load_s);
  const auto timelines = stmc::read_timelines_file(timeline);
  stmc::GenerateOptions o;
  o.sampler = steps == 100 ? stmc::SamplerKind::kDdpm : stmc::SamplerKind::kDdim;
  o.steps = steps == 100 ? 0 : steps;
  o.threads = 1;
  stmc::GenerateStats stats;
  t0 = Clock::now();
  const stmc::Motion m = engine.generate(timelines.front(), o, &stats);
  std::printf("generated %s: %d frames, %d %s steps, %.1f s end to end (texts through CLIP)\n",
              timeline.c_str(), m.n_frames, stats.steps, steps == 100 ? "DDPM" : "DDIM",
              seconds_since(t0));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 5, threads = 1, steps = 10;
  bool e2e = false;
  std::string tokens_path = golden("clip/formats/golden.json");
  std::string bpe = golden("clip/bpe_simple_vocab_16e6.txt.gz");
  std::string timeline = golden("timelines/walking_forward_wave_right_arm.txt");
  std::string out = "/tmp/stmc_clip_bench";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--reps")
      reps = std::atoi(next().c_str());
    else if (a == "--threads")
      threads = std::atoi(next().c_str());
    else if (a == "--tokens")
      tokens_path = next();
    else if (a == "--e2e")
      e2e = true;
    else if (a == "--bpe")
      bpe = next();
    else if (a == "--timeline")
      timeline = next();
    else if (a == "--steps")
      steps = std::atoi(next().c_str());
    else if (a == "--out")
      out = next();
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  stmc::bench::warn_if_openblas_env();
  stmc::core::tune_malloc();
  stmc::engine::configure_torch_threads(threads);
  try {
    stmc::model::ClipTextConfig c;  // ViT-B/32: 49408 / 77 / 512 / 8 / 12 / 2048 / 512
    auto t0 = Clock::now();
    const stmc::model::ClipTextTower tower = stmc::model::ClipTextTower::random(c, 1);
    std::printf("threads %d: random ViT-B/32 text tower, %.1f M parameters, made in %.1f s\n",
                threads, tower.parameter_count() / 1e6, seconds_since(t0));
    const torch::Tensor tokens = load_tokens(tokens_path, c.vocab_size);
    const int64_t n = tokens.size(0);
    const torch::Tensor eot = tokens.argmax(1).to(torch::kFloat64);
    std::printf("%ld texts, end token at position %.1f on average (max %ld)\n",
                static_cast<long>(n), eot.mean().item<double>(),
                static_cast<long>(eot.max().item<double>()));
    // Same result either way (checked here too).
    const double diff = (tower.encode_tokens(tokens, true) - tower.encode_tokens(tokens, false))
                            .abs()
                            .max()
                            .item<double>();
    std::printf("prefix cut vs all 77 positions: max |diff| %.2e\n", diff);
    std::printf("%-28s %12s %12s %8s\n", "case", "cut ms/text", "full ms/text", "speed-up");
    for (bool batched : {false, true}) {
      double ms[2];
      for (int cut = 1; cut >= 0; --cut) {
        const double t = median_time(reps, [&] {
          if (batched) {
            tower.encode_tokens(tokens, cut == 1);
          } else {
            for (int64_t i = 0; i < n; ++i) tower.encode_tokens(tokens.narrow(0, i, 1), cut == 1);
          }
        });
        ms[cut] = t * 1e3 / static_cast<double>(n);
      }
      std::printf("%-28s %12.2f %12.2f %7.1fx\n",
                  batched ? "all texts in one call" : "one text per call", ms[1], ms[0],
                  ms[0] / ms[1]);
    }
    if (e2e) return run_e2e(tower, bpe, timeline, steps, out);
  } catch (const stmc::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
