#include "train/training_batch.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "motion/body_part_features.h"
#include "motion/smplrifke.h"

namespace stmc::train {

namespace {
constexpr double kNormalizerEps = 1e-12;  // reference Normalizer eps
}

TextStats text_stats(const TrainingSet& data) {
  const int dim = data.vocab.dim();
  std::vector<double> sum(static_cast<size_t>(dim), 0.0), sq(static_cast<size_t>(dim), 0.0);
  int64_t n = 0;
  for (const auto& clip : data.train)
    for (const auto& cap : clip.captions)
      for (int id : cap.ids) {
        ++n;
        if (id == text::kUnknownToken) continue;  // a zero vector
        const float* v = data.vocab.vector(id);
        for (int k = 0; k < dim; ++k) {
          sum[k] += v[k];
          sq[k] += static_cast<double>(v[k]) * v[k];
        }
      }
  TextStats s;
  s.mean = torch::zeros({dim});
  s.std = torch::ones({dim});
  if (n < 2) return s;
  for (int k = 0; k < dim; ++k) {
    const double m = sum[k] / static_cast<double>(n);
    const double var = (sq[k] - static_cast<double>(n) * m * m) / static_cast<double>(n - 1);
    s.mean[k] = m;
    s.std[k] = var > 0 ? std::sqrt(var) : 1.0;
  }
  return s;
}

TrainBatch make_batch(const TrainingSet& data, const std::vector<TrainClip>& clips,
                      const std::vector<CropSpec>& crops, const TextStats& text, int n_tokens) {
  const int64_t n_b = static_cast<int64_t>(crops.size());
  const int64_t n_k = n_tokens;
  int64_t n_l = 1;
  for (const auto& c : crops) n_l = std::max<int64_t>(n_l, c.length);
  const int dim = data.vocab.dim();
  TrainBatch b;
  b.x0 = torch::zeros({n_b, n_l, kNumFeatures});
  b.mask = torch::zeros({n_b, n_l}, torch::kBool);
  torch::Tensor raw = torch::zeros({n_b, n_k, dim});
  b.tx_mask = torch::zeros({n_b, n_k}, torch::kBool);
  float* x = b.x0.data_ptr<float>();
  bool* m = b.mask.data_ptr<bool>();
  float* r = raw.data_ptr<float>();
  bool* tm = b.tx_mask.data_ptr<bool>();
  for (int64_t i = 0; i < n_b; ++i) {
    const CropSpec& c = crops[static_cast<size_t>(i)];
    const TrainClip& clip = clips[static_cast<size_t>(c.clip)];
    std::memcpy(x + i * n_l * kNumFeatures, data.frame(clip.offset + c.start),
                sizeof(float) * static_cast<size_t>(c.length) * kNumFeatures);
    std::fill(m + i * n_l, m + i * n_l + c.length, true);
    if (c.donor_clip >= 0) {  // the other body parts from the donor crop
      const TrainClip& donor = clips[static_cast<size_t>(c.donor_clip)];
      const BodyPartSet others = static_cast<BodyPartSet>(kAllBodyParts & ~c.keep_parts);
      const std::vector<int> dims = motion::body_part_set_feature_indices(others);
      for (int f = 0; f < c.length; ++f) {
        const float* src = data.frame(donor.offset + c.donor_start + f);
        float* dst = x + (i * n_l + f) * kNumFeatures;
        for (int d : dims) dst[d] = src[d];
      }
    }
    if (c.caption < 0) continue;
    const auto& ids = clip.captions[static_cast<size_t>(c.caption)].ids;
    for (size_t k = 0; k < std::min(ids.size(), static_cast<size_t>(n_k)); ++k) {
      tm[i * n_k + static_cast<int64_t>(k)] = true;
      if (ids[k] != text::kUnknownToken)
        std::memcpy(r + (i * n_k + static_cast<int64_t>(k)) * dim, data.vocab.vector(ids[k]),
                    sizeof(float) * static_cast<size_t>(dim));
    }
  }
  b.tx =
      (raw - text.mean) / (text.std + kNormalizerEps) * b.tx_mask.unsqueeze(-1).to(torch::kFloat32);
  return b;
}

torch::Tensor q_sample(const TrainBatch& b, const torch::Tensor& t, const torch::Tensor& noise,
                       const sampler::NoiseSchedule& schedule) {
  const auto& sa = schedule.sqrt_alphas_cumprod();
  const auto& sb = schedule.sqrt_one_minus_alphas_cumprod();
  const int64_t n_b = t.size(0);
  torch::Tensor ca = torch::empty({n_b, 1, 1}), cb = torch::empty({n_b, 1, 1});
  for (int64_t i = 0; i < n_b; ++i) {
    const auto k = static_cast<size_t>(t[i].item<int64_t>());
    ca[i] = static_cast<float>(sa[k]);
    cb[i] = static_cast<float>(sb[k]);
  }
  return (ca * b.x0 + cb * noise) * b.mask.unsqueeze(-1).to(torch::kFloat32);
}

torch::Tensor masked_sq_error_sum(const torch::Tensor& pred, const TrainBatch& b) {
  const torch::Tensor m = b.mask.unsqueeze(-1).to(torch::kFloat32);
  return ((pred - b.x0) * m).pow(2).sum();
}

int64_t valid_entries(const TrainBatch& b) {
  return b.mask.sum().item<int64_t>() * b.x0.size(2);
}

torch::Tensor loss_weights(const torch::Tensor& t, const sampler::NoiseSchedule& schedule,
                           double min_snr_gamma) {
  const int64_t n_b = t.size(0);
  torch::Tensor w = torch::ones({n_b});
  if (min_snr_gamma <= 0) return w;
  const auto& sa = schedule.sqrt_alphas_cumprod();
  const auto& sb = schedule.sqrt_one_minus_alphas_cumprod();
  float* pw = w.data_ptr<float>();
  for (int64_t i = 0; i < n_b; ++i) {
    const auto k = static_cast<size_t>(t[i].item<int64_t>());
    const double snr = (sa[k] * sa[k]) / std::max(1e-20, sb[k] * sb[k]);
    pw[i] = static_cast<float>(std::min(snr, min_snr_gamma) / min_snr_gamma);
  }
  return w;
}

torch::Tensor foot_displacement(const torch::Tensor& u) {
  const int64_t L = u.size(1);
  using namespace motion::smplrifke;
  // Local joint j (SMPL 1..23) sits at kLocalJoints + 3·(j − 1): the ankles and the feet.
  std::vector<torch::Tensor> joints;
  for (const int64_t j : {7, 8, 10, 11})
    joints.push_back(u.narrow(2, kLocalJoints + 3 * (j - 1), 3));
  const torch::Tensor p = torch::stack(joints, 2);                                  // [B, L, 4, 3]
  const torch::Tensor h = u.narrow(2, kRootHeight, 1);                              // [B, L, 1]
  const torch::Tensor v = u.narrow(2, kVelXY, 2).narrow(1, 0, L - 1).unsqueeze(2);  // [B,L−1,1,2]
  const torch::Tensor w = u.narrow(2, kVelHeading, 1).narrow(1, 0, L - 1).unsqueeze(2);
  const torch::Tensor p0 = p.narrow(1, 0, L - 1), p1 = p.narrow(1, 1, L - 1);
  const torch::Tensor c = torch::cos(w).squeeze(-1), s = torch::sin(w).squeeze(-1);  // [B,L−1,1]
  const torch::Tensor x1 = p1.select(3, 0), y1 = p1.select(3, 1);
  const torch::Tensor dx = c * x1 - s * y1 - p0.select(3, 0) + v.select(3, 0);
  const torch::Tensor dy = s * x1 + c * y1 - p0.select(3, 1) + v.select(3, 1);
  const torch::Tensor dz =
      (p1.select(3, 2) + h.narrow(1, 1, L - 1)) - (p0.select(3, 2) + h.narrow(1, 0, L - 1));
  return torch::stack({dx, dy, dz}, 3);  // [B, L−1, 4, 3]
}

torch::Tensor foot_loss_per_example(const torch::Tensor& pred, const TrainBatch& b,
                                    const LossOptions& o) {
  constexpr double kUnit = 0.01;  // metres per frame (0.2 m/s at 20 fps), also the contact limit
  const int64_t L = pred.size(1);
  if (L < 2) return torch::zeros({pred.size(0)});
  const torch::Tensor mean = o.mean.view({1, 1, -1}),
                      scale = (o.std + kNormalizerEps).view({1, 1, -1});
  const torch::Tensor d_pred = foot_displacement(pred * scale + mean);
  torch::Tensor d_data;
  {
    torch::NoGradGuard no_grad;
    d_data = foot_displacement(b.x0 * scale + mean);
  }
  const torch::Tensor pair =
      (b.mask.narrow(1, 0, L - 1) & b.mask.narrow(1, 1, L - 1)).to(torch::kFloat32);  // [B, L−1]
  const torch::Tensor contact = (d_data.norm(2, 3) < kUnit).to(torch::kFloat32);      // [B,L−1,4]
  const torch::Tensor weight =
      (o.foot_velocity_weight + o.foot_contact_weight * contact) * pair.unsqueeze(-1);
  const torch::Tensor se = ((d_pred - d_data) / kUnit).pow(2).sum(3);  // [B, L−1, 4]
  return (weight * se).sum(std::vector<int64_t>{1, 2});
}

torch::Tensor diffusion_loss_sum(model::MdmDenoiserImpl& net, const TrainBatch& b,
                                 const torch::Tensor& t, const torch::Tensor& noise,
                                 const sampler::NoiseSchedule& schedule, const LossOptions& o) {
  const torch::Tensor xt = q_sample(b, t, noise, schedule);
  const torch::Tensor pred = net.forward_train(xt, b.mask, t, b.tx, b.tx_mask);
  const torch::Tensor m = b.mask.unsqueeze(-1).to(torch::kFloat32);
  torch::Tensor sq = ((pred - b.x0) * m).pow(2);
  if (o.root_weight != 1) {
    torch::Tensor fw = torch::ones({pred.size(2)});
    // The root features [0, kRot6d): height, local velocity, heading velocity.
    fw.narrow(0, 0, motion::smplrifke::kRot6d).fill_(o.root_weight);
    sq = sq * fw;
  }
  if (o.min_snr_gamma <= 0 && !o.foot_terms()) return sq.sum();  // every example's weight is 1
  torch::Tensor per_example = sq.sum(std::vector<int64_t>{1, 2});
  if (o.foot_terms()) per_example = per_example + foot_loss_per_example(pred, b, o);
  return (per_example * loss_weights(t, schedule, o.min_snr_gamma)).sum();
}

torch::Tensor diffusion_loss(model::MdmDenoiserImpl& net, const TrainBatch& b,
                             const torch::Tensor& t, const torch::Tensor& noise,
                             const sampler::NoiseSchedule& schedule, const LossOptions& o) {
  const double n = static_cast<double>(std::max<int64_t>(1, valid_entries(b)));
  return diffusion_loss_sum(net, b, t, noise, schedule, o) / n;
}

}  // namespace stmc::train
