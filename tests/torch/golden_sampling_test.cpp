// Golden sampling: every case of sampling_cases.json (golden README §5) through our sampler with
// the reference's denoiser `a`, the golden noise generator and the case's plans. Compares
// xt_after_tS, x0_norm, x0_unnorm and the decoded joints with the README §5 table's tolerances.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>

#include "core/file_util.h"
#include "core/malloc_tuning.h"
#include "io/safetensors.h"
#include "model/mdm_denoiser.h"
#include "motion/feature_normalizer.h"
#include "motion/smplrifke.h"
#include "sampler/timeline_sampler.h"
#include "test_support.h"
#include "timeline/plan_json.h"

using namespace stmc;
using namespace stmc::sampler;

namespace {

// The golden README §5 table (float32): one to three steps, x0 after 100 steps (normalized and
// not), joints (m).
constexpr double kXtTol = 1e-5;
constexpr double kX0NormTol = 1e-3;
constexpr double kX0UnnormTol = 1e-3;
constexpr double kJointsTol = 2e-3;

// The MDM-SMPL denoiser of the model module, loaded from the golden denoiser_X.safetensors with
// its architecture from denoiser_cases.json; nullptr (and a failure) when the index has none.
std::unique_ptr<Denoiser> load_golden_denoiser(const std::string& name) {
  const auto cases =
      nlohmann::json::parse(core::read_file(test::golden_path("denoiser_cases.json")));
  for (const auto& c : cases.at("configs")) {
    if ("denoiser_" + c.at("name").get<std::string>() != name) continue;
    model::MdmConfig m;
    m.nfeats = c.at("nfeats");
    m.tx_dim = c.at("tx_dim");
    m.latent_dim = c.at("latent_dim");
    m.num_layers = c.at("num_layers");
    m.num_heads = c.at("num_heads");
    m.ff_size = c.at("ff_size");
    m.nb_registers = c.at("nb_registers");
    m.n_text_tokens = c.at("n_text_tokens");
    m.activation = c.at("activation");
    return model::MdmModel::from_state_dict(
        m, io::SafeTensors::load(test::golden_path(name + ".safetensors")), name);
  }
  ADD_FAILURE() << "denoiser_cases.json has no config for " << name;
  return nullptr;
}

nlohmann::json sampling_index() {
  return nlohmann::json::parse(core::read_file(test::golden_path("sampling_cases.json")));
}

motion::FeatureNormalizer normalizer(const io::SafeTensors& st, const std::string& prefix) {
  return motion::FeatureNormalizer(st.get(prefix + ".mean").to_f64(),
                                   st.get(prefix + ".std").to_f64());
}

torch::Tensor to_tensor(const io::TensorData& t) {
  std::vector<float> v = t.to_f32();
  return torch::from_blob(v.data(), t.shape, torch::kFloat32).clone();
}

// [bs, K, 512] raw -> normalized (reference prepare_tx_emb, float32), mask all true (K = 1).
torch::Tensor normalized_tokens(const io::TensorData& raw, const motion::FeatureNormalizer& n) {
  std::vector<float> v = n.normalized(raw.to_f32());
  return torch::from_blob(v.data(), raw.shape, torch::kFloat32).clone();
}

struct MaxErr {
  double value = 0;
  void add(const torch::Tensor& a, const torch::Tensor& b) {
    value = std::max(value, (a - b).abs().max().item<double>());
  }
};

std::vector<Plan> case_plans(const nlohmann::json& c) {
  std::vector<Plan> plans;
  for (const auto& p : c.at("plans")) plans.push_back(timeline::plan_from_json(p));
  return plans;
}

}  // namespace

// SINC-lerp only post-processes the SINC result (same noise, same trajectory), so the golden
// sinc x0 through our lerp must give the golden sinc_lerp x0. Needs no denoiser.
TEST(GoldenSampling, SincLerpOfGoldenSincResult) {
  const auto index = sampling_index();
  int n = 0;
  for (const auto& c : index.at("cases")) {
    if (c.at("mode") != "sinc_lerp") continue;
    // Its sinc twin: the sinc case with the same noise seed.
    const nlohmann::json* twin = nullptr;
    for (const auto& o : index.at("cases")) {
      if (o.at("mode") == "sinc" && o.at("noise_seed") == c.at("noise_seed")) twin = &o;
    }
    ASSERT_NE(twin, nullptr) << c.at("name");
    const auto lerp = io::SafeTensors::load(test::golden_path(c.at("file")));
    const auto sinc = io::SafeTensors::load(test::golden_path(twin->at("file")));
    const CropLayout layout(case_plans(c), smplrifke_body_part_features(), 205);
    MaxErr err;
    err.add(layout.lerp_transitions(to_tensor(sinc.get("x0_norm"))),
            to_tensor(lerp.get("x0_norm")));
    std::printf("[ golden  ] %-28s lerp of golden sinc x0: max err %.3g\n",
                c.at("name").get<std::string>().c_str(), err.value);
    EXPECT_LE(err.value, kX0NormTol) << c.at("name");
    ++n;
  }
  EXPECT_GT(n, 0) << "sampling_cases.json lists no sinc_lerp case (a samp_*_sinc_lerp"
                     ".safetensors with its sinc twin would hold one)";
  std::printf("[ golden  ] %d sinc_lerp cases\n", n);
}

namespace {

// One golden case, end to end (registered per case below so ctest runs them in parallel).
void run_golden_case(const nlohmann::json& c) {
  core::tune_malloc();
  {
    const std::string name = c.at("name");
    const std::string den_file = c.at("denoiser").get<std::string>() + ".safetensors";
    std::unique_ptr<Denoiser> den = load_golden_denoiser(c.at("denoiser"));
    ASSERT_NE(den, nullptr) << name;
    const auto weights = io::SafeTensors::load(test::golden_path(den_file));
    const auto text_norm = normalizer(weights, "text_normalizer");
    const auto motion_norm = normalizer(weights, "motion_normalizer");
    const auto data = io::SafeTensors::load(test::golden_path(c.at("file")));
    const std::vector<Plan> plans = case_plans(c);

    CropTexts texts;
    texts.tx = normalized_tokens(data.get("tx_raw"), text_norm);                // [bs, 1, 512]
    texts.tx_uncond = normalized_tokens(data.get("tx_uncond_raw"), text_norm);  // [bs, 1, 512]
    texts.tx_mask = torch::ones({texts.tx.size(0), texts.tx.size(1)}, torch::kBool);
    texts.tx_uncond_mask = torch::ones({texts.tx.size(0), texts.tx.size(1)}, torch::kBool);
    for (int64_t k = 0; k < texts.tx.size(0); ++k) {
      texts.cond_is_uncond.push_back(texts.tx[k].equal(texts.tx_uncond[k]));
    }

    const std::string mode = c.at("mode");
    SamplerOptions opt;
    opt.mode = mode == "sinc"        ? SamplingMode::kSinc
               : mode == "sinc_lerp" ? SamplingMode::kSincLerp
                                     : SamplingMode::kStmc;  // stmc, onetext, singletrack
    opt.guidance = c.at("guidance");
    const auto debug_steps = c.at("debug_steps").get<std::vector<int> >();
    const bool sinc = opt.mode != SamplingMode::kStmc;
    const std::vector<int> lengths = c.at("all_lengths").get<std::vector<int> >();
    MaxErr xt_err;
    int xt_checked = 0;
    opt.hooks.on_step = [&](int t, const torch::Tensor& x) {
      if (std::find(debug_steps.begin(), debug_steps.end(), t) == debug_steps.end()) return;
      const torch::Tensor want = to_tensor(data.get("xt_after_t" + std::to_string(t)));
      ASSERT_EQ(want.sizes(), x.sizes()) << name << " t=" << t;
      if (!sinc) {
        xt_err.add(x, want);
      } else {  // padded crop frames carry the reference denoiser's garbage: valid frames only
        for (size_t k = 0; k < lengths.size(); ++k) {
          xt_err.add(x[k].narrow(0, 0, lengths[k]), want[k].narrow(0, 0, lengths[k]));
        }
      }
      ++xt_checked;
    };
    GoldenNoise noise(c.at("noise_seed").get<uint64_t>());
    const NoiseSchedule schedule = NoiseSchedule::cosine(c.at("timesteps"));
    const SampleResult r =
        sample_timelines(*den, schedule, plans, texts, smplrifke_body_part_features(), noise, opt);
    EXPECT_EQ(noise.draws(), c.at("noise_draws").get<int64_t>()) << name;
    EXPECT_EQ(xt_checked, static_cast<int>(debug_steps.size())) << name;

    MaxErr x0_err, unnorm_err, joints_err;
    const torch::Tensor x0 = r.x0.contiguous();  // [S, T, 205]
    x0_err.add(x0, to_tensor(data.get("x0_norm")));
    std::vector<float> un(x0.data_ptr<float>(), x0.data_ptr<float>() + x0.numel());
    un = motion_norm.unnormalized(std::move(un));
    const torch::Tensor x0_un = torch::from_blob(un.data(), x0.sizes(), torch::kFloat32).clone();
    if (data.has("x0_unnorm")) unnorm_err.add(x0_un, to_tensor(data.get("x0_unnorm")));
    for (size_t i = 0; i < plans.size(); ++i) {
      const int max_t = plans[i].max_t;
      const torch::Tensor seq = x0_un[i].narrow(0, 0, max_t).contiguous();  // [max_t, 205]
      const auto dec = motion::smplrifke::decode(seq.data_ptr<float>(), max_t);
      const torch::Tensor joints =
          torch::tensor(dec.joints, torch::kFloat64).view({max_t, 24, 3}).to(torch::kFloat32);
      joints_err.add(joints, to_tensor(data.get("joints." + std::to_string(i))));
    }
    std::printf(
        "[ golden  ] %-32s xt(%zu steps) %.2e  x0_norm %.2e  x0_unnorm %.2e%s  joints %.2e m\n",
        name.c_str(), debug_steps.size(), xt_err.value, x0_err.value, unnorm_err.value,
        data.has("x0_unnorm") ? "" : "(n/a)", joints_err.value);
    EXPECT_LE(xt_err.value, kXtTol) << name;
    EXPECT_LE(x0_err.value, kX0NormTol) << name;
    EXPECT_LE(unnorm_err.value, kX0UnnormTol) << name;
    EXPECT_LE(joints_err.value, kJointsTol) << name;
  }
}

class GoldenSamplingCase : public testing::Test {
 public:
  explicit GoldenSamplingCase(nlohmann::json c) : case_(std::move(c)) {}
  void TestBody() override { run_golden_case(case_); }

 private:
  nlohmann::json case_;
};

// Cases are discovered from sampling_cases.json when the binary starts: one test per case,
// GoldenSampling/Case.<name>. The count test fails if the index cannot be read or is empty.
const int kRegisteredCases = [] {
  int n = 0;
  try {
    const nlohmann::json index = sampling_index();
    for (const auto& c : index.at("cases")) {
      const std::string name = "Case." + c.at("name").get<std::string>();
      testing::RegisterTest("GoldenSampling", name.c_str(), nullptr, nullptr, __FILE__, __LINE__,
                            [c]() -> testing::Test* { return new GoldenSamplingCase(c); });
      ++n;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "golden sampling cases: %s\n", e.what());
    return -1;
  }
  return n;
}();

}  // namespace

TEST(GoldenSampling, CasesDiscovered) {
  ASSERT_GT(kRegisteredCases, 0) << "could not read " << test::golden_path("sampling_cases.json");
  EXPECT_EQ(kRegisteredCases, static_cast<int>(sampling_index().at("cases").size()));
  std::printf("[ golden  ] %d sampling cases registered (GoldenSampling.Case.*)\n",
              kRegisteredCases);
}
