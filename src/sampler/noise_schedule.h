// The diffusion schedule of MDM-SMPL: CosineBetaSchedule(s = 0.008) with T steps and the derived
// constants of GaussianDiffusion.add_constants (spec §4, golden README §1). Everything is kept in
// double, as the reference keeps float64 buffers; samplers cast a value to float32 only when it
// multiplies a tensor (the reference's extract(...).to(tensor)).
#pragma once

#include <vector>

namespace stmc::sampler {

class NoiseSchedule {
 public:
  // Cosine schedule (Nichol & Dhariwal 2021): ᾱ(x) = cos(((x/T)+s)/(1+s)·π/2)², normalised by
  // ᾱ(0), β_t = 1 − ᾱ(t+1)/ᾱ(t) clipped to [0, 0.999]. Throws Error(kInvalidInput) for T < 1.
  static NoiseSchedule cosine(int timesteps = 100, double s = 0.008);

  int timesteps() const { return static_cast<int>(betas_.size()); }

  // All indexed by t = 0..T-1 (sampling runs t = T-1 -> 0).
  const std::vector<double>& betas() const { return betas_; }
  const std::vector<double>& alphas() const { return alphas_; }
  const std::vector<double>& alphas_cumprod() const { return alphas_cumprod_; }
  const std::vector<double>& alphas_cumprod_prev() const { return alphas_cumprod_prev_; }
  const std::vector<double>& sqrt_alphas_cumprod() const { return sqrt_alphas_cumprod_; }
  const std::vector<double>& sqrt_one_minus_alphas_cumprod() const {
    return sqrt_one_minus_alphas_cumprod_;
  }
  // β_t(1−ᾱ_{t−1})/(1−ᾱ_t). The reference uses this *variance* as the noise standard deviation.
  const std::vector<double>& posterior_variance() const { return posterior_variance_; }
  // β_t·√ᾱ_{t−1}/(1−ᾱ_t): multiplies x0 in the posterior mean.
  const std::vector<double>& posterior_mean_coef1() const { return posterior_mean_coef1_; }
  // (1−ᾱ_{t−1})·√α_t/(1−ᾱ_t): multiplies x_t in the posterior mean.
  const std::vector<double>& posterior_mean_coef2() const { return posterior_mean_coef2_; }

 private:
  explicit NoiseSchedule(std::vector<double> betas);

  std::vector<double> betas_, alphas_, alphas_cumprod_, alphas_cumprod_prev_;
  std::vector<double> sqrt_alphas_cumprod_, sqrt_one_minus_alphas_cumprod_;
  std::vector<double> posterior_variance_, posterior_mean_coef1_, posterior_mean_coef2_;
};

}  // namespace stmc::sampler
