#include "motion/feature_normalizer.h"

#include <cmath>
#include <string>

#include "stmc/error.h"

namespace stmc::motion {

FeatureNormalizer::FeatureNormalizer(std::vector<double> mean, std::vector<double> stddev)
    : mean_(std::move(mean)), std_(std::move(stddev)) {
  if (mean_.empty()) throw_invalid("normalizer: the mean is empty");
  if (mean_.size() != std_.size())
    throw_invalid("normalizer: mean has " + std::to_string(mean_.size()) + " values but std has " +
                  std::to_string(std_.size()));
  for (size_t i = 0; i < mean_.size(); ++i) {
    if (!std::isfinite(mean_[i]) || !std::isfinite(std_[i]) || std_[i] < 0)
      throw_invalid("normalizer: feature " + std::to_string(i) + " has mean " +
                    std::to_string(mean_[i]) + " and std " + std::to_string(std_[i]) +
                    " (need finite values and std >= 0)");
  }
  mean_f_.resize(mean_.size());
  denom_f_.resize(mean_.size());
  for (size_t i = 0; i < mean_.size(); ++i) {
    mean_f_[i] = static_cast<float>(mean_[i]);
    denom_f_[i] = static_cast<float>(std_[i]) + static_cast<float>(kEps);
  }
}

FeatureNormalizer FeatureNormalizer::from_data(const std::vector<double>& rows, int dim) {
  if (dim < 1) throw_invalid("normalizer: the feature dimension must be positive");
  const size_t d = static_cast<size_t>(dim);
  if (rows.size() % d != 0)
    throw_invalid("normalizer: " + std::to_string(rows.size()) +
                  " values are not a whole number of rows of " + std::to_string(dim));
  const size_t n = rows.size() / d;
  if (n < 2) throw_invalid("normalizer: statistics need at least 2 rows, got " + std::to_string(n));
  // Two passes (mean, then squared deviations) for accuracy on large sets.
  std::vector<double> mean(d, 0.0), var(d, 0.0);
  for (size_t r = 0; r < n; ++r)
    for (size_t i = 0; i < d; ++i) mean[i] += rows[r * d + i];
  for (size_t i = 0; i < d; ++i) mean[i] /= static_cast<double>(n);
  for (size_t r = 0; r < n; ++r)
    for (size_t i = 0; i < d; ++i) {
      const double e = rows[r * d + i] - mean[i];
      var[i] += e * e;
    }
  for (size_t i = 0; i < d; ++i) var[i] = std::sqrt(var[i] / static_cast<double>(n - 1));
  return FeatureNormalizer(std::move(mean), std::move(var));
}

void FeatureNormalizer::normalize(double* x, size_t n_rows) const {
  const size_t d = mean_.size();
  for (size_t r = 0; r < n_rows; ++r)
    for (size_t i = 0; i < d; ++i) x[r * d + i] = (x[r * d + i] - mean_[i]) / (std_[i] + kEps);
}

void FeatureNormalizer::unnormalize(double* x, size_t n_rows) const {
  const size_t d = mean_.size();
  for (size_t r = 0; r < n_rows; ++r)
    for (size_t i = 0; i < d; ++i) x[r * d + i] = x[r * d + i] * (std_[i] + kEps) + mean_[i];
}

void FeatureNormalizer::normalize(float* x, size_t n_rows) const {
  const size_t d = mean_f_.size();
  for (size_t r = 0; r < n_rows; ++r)
    for (size_t i = 0; i < d; ++i) x[r * d + i] = (x[r * d + i] - mean_f_[i]) / denom_f_[i];
}

void FeatureNormalizer::unnormalize(float* x, size_t n_rows) const {
  const size_t d = mean_f_.size();
  for (size_t r = 0; r < n_rows; ++r)
    for (size_t i = 0; i < d; ++i) x[r * d + i] = x[r * d + i] * denom_f_[i] + mean_f_[i];
}

size_t FeatureNormalizer::rows_of(size_t size) const {
  if (mean_.empty()) throw_invalid("normalizer: no statistics loaded");
  if (size % mean_.size() != 0)
    throw_invalid("normalizer: " + std::to_string(size) +
                  " values are not a whole number of rows of " + std::to_string(mean_.size()));
  return size / mean_.size();
}

std::vector<double> FeatureNormalizer::normalized(std::vector<double> x) const {
  normalize(x.data(), rows_of(x.size()));
  return x;
}
std::vector<double> FeatureNormalizer::unnormalized(std::vector<double> x) const {
  unnormalize(x.data(), rows_of(x.size()));
  return x;
}
std::vector<float> FeatureNormalizer::normalized(std::vector<float> x) const {
  normalize(x.data(), rows_of(x.size()));
  return x;
}
std::vector<float> FeatureNormalizer::unnormalized(std::vector<float> x) const {
  unnormalize(x.data(), rows_of(x.size()));
  return x;
}

}  // namespace stmc::motion
