#include "eval/retrieval_metrics.h"

#include <cmath>
#include <random>
#include <string>

#include "stmc/error.h"

namespace stmc::eval {

void Embeddings::append(const double* v) {
  rows.insert(rows.end(), v, v + dim);
}

Embeddings l2_normalized(const Embeddings& e) {
  Embeddings out = e;
  for (int i = 0; i < e.size(); ++i) {
    double* r = out.rows.data() + static_cast<size_t>(i) * e.dim;
    double n = 0;
    for (int d = 0; d < e.dim; ++d) n += r[d] * r[d];
    n = std::sqrt(n);
    if (n > 0)
      for (int d = 0; d < e.dim; ++d) r[d] /= n;
  }
  return out;
}

double cosine(const double* a, const double* b, int dim) {
  double ab = 0, aa = 0, bb = 0;
  for (int d = 0; d < dim; ++d) {
    ab += a[d] * b[d];
    aa += a[d] * a[d];
    bb += b[d] * b[d];
  }
  if (aa == 0 || bb == 0) return 0;
  return ab / std::sqrt(aa * bb);
}

int retrieval_rank(const double* query, const Embeddings& candidates, int correct) {
  const double target = cosine(query, candidates.row(correct), candidates.dim);
  int rank = 0;
  for (int k = 0; k < candidates.size(); ++k)
    if (k != correct && cosine(query, candidates.row(k), candidates.dim) > target) ++rank;
  return rank;
}

SemanticScores semantic_scores(const Embeddings& crops, const Embeddings& texts,
                               const Embeddings& gt_motions, const std::vector<int>& label) {
  const int n = crops.size(), k = texts.size();
  if (crops.dim != texts.dim || texts.dim != gt_motions.dim || gt_motions.size() != k)
    throw_invalid(
        "semantic_scores: crops, texts and ground-truth motions must share the "
        "embedding size, with one ground-truth motion per text");
  if (static_cast<int>(label.size()) != n)
    throw_invalid("semantic_scores: " + std::to_string(label.size()) + " labels for " +
                  std::to_string(n) + " crops");
  SemanticScores s;
  s.count = n;
  if (n == 0) return s;
  for (int i = 0; i < n; ++i) {
    const int l = label[i];
    if (l < 0 || l >= k)
      throw_invalid("semantic_scores: label " + std::to_string(l) + " of crop " +
                    std::to_string(i) + " is not a text index in [0, " + std::to_string(k) + ")");
    const int rank = retrieval_rank(crops.row(i), texts, l);
    s.r1 += rank < 1 ? 1 : 0;
    s.r3 += rank < 3 ? 1 : 0;
    s.m2t += (cosine(crops.row(i), texts.row(l), crops.dim) + 1) / 2;
    s.m2m += (cosine(crops.row(i), gt_motions.row(l), crops.dim) + 1) / 2;
  }
  s.r1 *= 100.0 / n;
  s.r3 *= 100.0 / n;
  s.m2t /= n;
  s.m2m /= n;
  return s;
}

std::vector<int> random_crop_starts(int n_frames, int crop_frames, int count, uint64_t seed) {
  std::vector<int> starts(count > 0 ? count : 0, 0);
  if (n_frames <= crop_frames) return starts;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> dist(0, n_frames - crop_frames);
  for (int& s : starts) s = dist(rng);
  return starts;
}

}  // namespace stmc::eval
