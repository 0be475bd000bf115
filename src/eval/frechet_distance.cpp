#include "eval/frechet_distance.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "stmc/error.h"

namespace stmc::eval {

GaussianStats gaussian_stats(const std::vector<double>& rows, int dim) {
  if (dim < 1 || rows.size() % static_cast<size_t>(dim) != 0)
    throw_invalid("gaussian_stats: " + std::to_string(rows.size()) +
                  " values are not rows of dim " + std::to_string(dim));
  const int n = static_cast<int>(rows.size() / dim);
  if (n < 2) throw_invalid("gaussian_stats: need at least 2 embeddings, got " + std::to_string(n));
  GaussianStats s;
  s.dim = dim;
  s.count = n;
  s.mean.assign(dim, 0.0);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < dim; ++d) s.mean[d] += rows[static_cast<size_t>(i) * dim + d];
  for (double& m : s.mean) m /= n;
  s.cov.assign(static_cast<size_t>(dim) * dim, 0.0);
  std::vector<double> c(dim);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dim; ++d) c[d] = rows[static_cast<size_t>(i) * dim + d] - s.mean[d];
    for (int a = 0; a < dim; ++a)
      for (int b = a; b < dim; ++b) s.cov[static_cast<size_t>(a) * dim + b] += c[a] * c[b];
  }
  for (int a = 0; a < dim; ++a)
    for (int b = a; b < dim; ++b) {
      const double v = s.cov[static_cast<size_t>(a) * dim + b] / (n - 1);
      s.cov[static_cast<size_t>(a) * dim + b] = v;
      s.cov[static_cast<size_t>(b) * dim + a] = v;
    }
  return s;
}

void symmetric_eigen(const std::vector<double>& m, int n, std::vector<double>* values,
                     std::vector<double>* vectors) {
  std::vector<double> a = m;
  std::vector<double>& v = *vectors;
  v.assign(static_cast<size_t>(n) * n, 0.0);
  for (int i = 0; i < n; ++i) v[static_cast<size_t>(i) * n + i] = 1.0;
  auto A = [&](int i, int j) -> double& { return a[static_cast<size_t>(i) * n + j]; };
  auto V = [&](int i, int j) -> double& { return v[static_cast<size_t>(i) * n + j]; };
  double scale = 0;
  for (double x : a) scale = std::max(scale, std::abs(x));
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) off += A(i, j) * A(i, j);
    if (off <= 1e-30 * std::max(scale * scale, 1e-300)) break;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        if (A(p, q) == 0.0) continue;
        // The rotation that zeroes A(p, q) (Golub & Van Loan, symmetric Schur).
        const double theta = (A(q, q) - A(p, p)) / (2.0 * A(p, q));
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < n; ++k) {
          const double akp = A(k, p), akq = A(k, q);
          A(k, p) = c * akp - s * akq;
          A(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {
          const double apk = A(p, k), aqk = A(q, k);
          A(p, k) = c * apk - s * aqk;
          A(q, k) = s * apk + c * aqk;
        }
        for (int k = 0; k < n; ++k) {
          const double vkp = V(k, p), vkq = V(k, q);
          V(k, p) = c * vkp - s * vkq;
          V(k, q) = s * vkp + c * vkq;
        }
      }
  }
  // Sort ascending, permuting the eigenvector columns with the values.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int x, int y) { return A(x, x) < A(y, y); });
  values->resize(n);
  std::vector<double> sorted(static_cast<size_t>(n) * n);
  for (int c = 0; c < n; ++c) {
    (*values)[c] = A(order[c], order[c]);
    for (int r = 0; r < n; ++r) sorted[static_cast<size_t>(r) * n + c] = V(r, order[c]);
  }
  v = std::move(sorted);
}

double frechet_distance(const GaussianStats& a, const GaussianStats& b) {
  if (a.dim != b.dim || a.dim < 1)
    throw_invalid("frechet_distance: statistics of different dimensions (" + std::to_string(a.dim) +
                  " vs " + std::to_string(b.dim) + ")");
  const int n = a.dim;
  double d = 0;
  for (int i = 0; i < n; ++i) d += (a.mean[i] - b.mean[i]) * (a.mean[i] - b.mean[i]);
  for (int i = 0; i < n; ++i)
    d += a.cov[static_cast<size_t>(i) * n + i] + b.cov[static_cast<size_t>(i) * n + i];
  // S = Σ₁^½ (PSD square root; tiny negative eigenvalues from rounding are clamped to 0).
  std::vector<double> w, q;
  symmetric_eigen(a.cov, n, &w, &q);
  std::vector<double> s(static_cast<size_t>(n) * n, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double x = 0;
      for (int k = 0; k < n; ++k)
        x += q[static_cast<size_t>(i) * n + k] * std::sqrt(std::max(w[k], 0.0)) *
             q[static_cast<size_t>(j) * n + k];
      s[static_cast<size_t>(i) * n + j] = x;
    }
  // M = S Σ₂ S (symmetric PSD); tr(M^½) = Σ √λ.
  std::vector<double> t(static_cast<size_t>(n) * n, 0.0), m(static_cast<size_t>(n) * n, 0.0);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      const double sik = s[static_cast<size_t>(i) * n + k];
      for (int j = 0; j < n; ++j)
        t[static_cast<size_t>(i) * n + j] += sik * b.cov[static_cast<size_t>(k) * n + j];
    }
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      const double tik = t[static_cast<size_t>(i) * n + k];
      for (int j = 0; j < n; ++j)
        m[static_cast<size_t>(i) * n + j] += tik * s[static_cast<size_t>(k) * n + j];
    }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {  // symmetrize against rounding
      const double avg =
          0.5 * (m[static_cast<size_t>(i) * n + j] + m[static_cast<size_t>(j) * n + i]);
      m[static_cast<size_t>(i) * n + j] = m[static_cast<size_t>(j) * n + i] = avg;
    }
  std::vector<double> lam, unused;
  symmetric_eigen(m, n, &lam, &unused);
  double tr_sqrt = 0;
  for (double l : lam) tr_sqrt += std::sqrt(std::max(l, 0.0));
  return d - 2.0 * tr_sqrt;
}

}  // namespace stmc::eval
