// Diagnostic (issue 26): how much a model's x0 prediction relies on the text, on a dataset clip.
//   text_reliance MODEL DATASET_DIR CLIP_ID CAPTION [CLIP_ID CAPTION ...]
// For each clip (its first 200 frames at most): x_t = sqrt(ᾱ_t)·x0 + sqrt(1 − ᾱ_t)·ε with one
// fixed ε (torch seed 7), then the model's x0 prediction with the caption and with "" (the
// unconditional tokens the sampler uses), at t = 10, 30, 50, 70, 90, 95, 99. Printed per t: the
// mean squared error of each prediction against x0 in normalized feature space, their ratio
// (cond / uncond: below 1 where the text helps), and the range (max − min) of the predicted root
// height (feature 0, metres), beside the clip's own. docs/training.md, "What the text does".
#include <torch/torch.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "model/glove_text_encoder.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "motion/smplrifke.h"
#include "sampler/noise_schedule.h"
#include "stmc/error.h"

namespace {

constexpr int kNumFeats = stmc::motion::smplrifke::kNumFeats;

int run(int argc, char** argv) {
  using namespace stmc;
  torch::set_num_threads(1);
  const std::string model_path = argv[1], dataset = argv[2];
  const auto file = model::ModelFile::load(model_path);
  auto m = model::MdmModel::from_model_file(file, model_path);
  const auto text = model::embedded_text_encoder(file, model_path);
  const auto index = nlohmann::json::parse(core::read_file(dataset + "/index.json"));
  const auto feats =
      io::SafeTensors::load(dataset + "/features.safetensors").get("features").to_f64();
  const auto sched = sampler::NoiseSchedule::cosine(100);
  const auto uncond = text->encode({""});
  for (int a = 3; a + 1 < argc; a += 2) {
    const std::string id = argv[a], caption = argv[a + 1];
    const nlohmann::json* clip = nullptr;
    for (const auto& c : index.at("clips"))
      if (c.at("id") == id) clip = &c;
    if (!clip) throw_invalid(dataset + "/index.json: no clip \"" + id + "\"");
    const int64_t off = clip->at("offset").get<int64_t>();
    const int64_t n = std::min<int64_t>(clip->at("n_frames").get<int64_t>(), 200);
    torch::Tensor x0 = torch::empty({1, n, kNumFeats});
    for (int64_t i = 0; i < n * kNumFeats; ++i)
      x0.data_ptr<float>()[i] = static_cast<float>(feats[static_cast<size_t>(off * kNumFeats + i)]);
    const torch::Tensor height = x0.select(2, 0);
    std::printf("%s \"%s\": %lld frames, root height range %.2f m\n", id.c_str(), caption.c_str(),
                static_cast<long long>(n), (height.max() - height.min()).item<float>());
    x0 = m->normalize_motion(x0);
    torch::manual_seed(7);
    const torch::Tensor eps = torch::randn_like(x0);
    const auto cond = text->encode({caption});
    for (int t : {10, 30, 50, 70, 90, 95, 99}) {
      const auto k = static_cast<size_t>(t);
      sampler::DenoiserInput in;
      in.x = static_cast<float>(sched.sqrt_alphas_cumprod()[k]) * x0 +
             static_cast<float>(sched.sqrt_one_minus_alphas_cumprod()[k]) * eps;
      in.mask = torch::ones({1, n}, torch::kBool);
      in.t = torch::full({1}, t, torch::kInt64);
      double loss[2], range[2];
      for (int u = 0; u < 2; ++u) {
        const auto& tokens = u ? uncond : cond;
        in.tx = m->normalize_text(tokens.tokens, tokens.mask);
        in.tx_mask = tokens.mask;
        const torch::Tensor y = m->forward(in);
        loss[u] = (y - x0).pow(2).mean().item<double>();
        const torch::Tensor h = m->unnormalize_motion(y).select(2, 0);
        range[u] = (h.max() - h.min()).item<double>();
      }
      std::printf(
          "  t=%2d  loss cond %.4f uncond %.4f (ratio %.2f)  predicted root height range cond "
          "%.2f m, uncond %.2f m\n",
          t, loss[0], loss[1], loss[0] / loss[1], range[0], range[1]);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5 || argc % 2 == 0) {
    std::fprintf(stderr, "usage: %s MODEL DATASET_DIR CLIP_ID CAPTION [CLIP_ID CAPTION ...]\n",
                 argv[0]);
    return 2;
  }
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "text_reliance: %s\n", e.what());
    return 2;
  }
}
