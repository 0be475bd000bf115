// Per-feature standardisation of motion (205) or text (512) features, as the reference
// `src/normalizer.py`: normalize x -> (x - mean) / (std + 1e-12), inverse x * (std + 1e-12) + mean.
// Statistics as `train.save_stats`: frame-wise mean and unbiased standard deviation (spec §4).
// The float32 paths compute in float32 with the statistics rounded to float32, as torch does on
// the float32 buffers, so they reproduce the reference's rounding.
#pragma once

#include <cstddef>
#include <vector>

namespace stmc::motion {

class FeatureNormalizer {
 public:
  static constexpr double kEps = 1e-12;

  FeatureNormalizer() = default;
  // mean, stddev: [D]. Throws Error(kInvalidInput) when the sizes differ, D == 0, a value is not
  // finite or a std is negative.
  FeatureNormalizer(std::vector<double> mean, std::vector<double> stddev);

  // rows: [N, dim], N >= 2 (the unbiased std divides by N - 1).
  static FeatureNormalizer from_data(const std::vector<double>& rows, int dim);

  int dim() const { return static_cast<int>(mean_.size()); }
  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& stddev() const { return std_; }

  // In place on x: [n_rows, dim] row-major.
  void normalize(double* x, size_t n_rows) const;
  void unnormalize(double* x, size_t n_rows) const;
  void normalize(float* x, size_t n_rows) const;
  void unnormalize(float* x, size_t n_rows) const;

  // Copies; x.size() must be a multiple of dim() (else Error(kInvalidInput)).
  std::vector<double> normalized(std::vector<double> x) const;
  std::vector<double> unnormalized(std::vector<double> x) const;
  std::vector<float> normalized(std::vector<float> x) const;
  std::vector<float> unnormalized(std::vector<float> x) const;

 private:
  size_t rows_of(size_t size) const;

  std::vector<double> mean_, std_;
  std::vector<float> mean_f_, denom_f_;  // float32 mean and float32(std) + 1e-12f
};

}  // namespace stmc::motion
