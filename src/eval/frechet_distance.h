// The Fréchet distance between two Gaussians fitted to embeddings (FID, spec §10):
//   d = ‖μ₁ − μ₂‖² + tr(Σ₁) + tr(Σ₂) − 2·tr((Σ₁^½ Σ₂ Σ₁^½)^½),
// which equals the usual tr(Σ₁ + Σ₂ − 2(Σ₁Σ₂)^½) (the matrices are similar) but only needs
// symmetric eigendecompositions, so it is real by construction: no scipy sqrtm retries.
#pragma once

#include <vector>

namespace stmc::eval {

struct GaussianStats {
  int dim = 0;
  int count = 0;
  std::vector<double> mean;  // [dim]
  std::vector<double> cov;   // [dim, dim], unbiased (divides by count − 1, as np.cov)
};

// rows: [n, dim] row-major. Needs n >= 2.
GaussianStats gaussian_stats(const std::vector<double>& rows, int dim);
double frechet_distance(const GaussianStats& a, const GaussianStats& b);

// Eigenvalues (ascending) and eigenvectors (columns of `vectors`, [n, n] row-major) of a
// symmetric matrix, by cyclic Jacobi rotations (double precision).
void symmetric_eigen(const std::vector<double>& m, int n, std::vector<double>* values,
                     std::vector<double>* vectors);

}  // namespace stmc::eval
