// Per-crop semantic metrics from embeddings (spec §10, TMR protocol): R@1, R@3 and the
// TMR-scores M2T and M2M, plus FID+ crop placement. Embeddings are rows of `dim` doubles and are
// L2-normalized here (cosine similarity, as TMR's get_sim_matrix).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace stmc::eval {

// Row-major [n, dim] embeddings.
struct Embeddings {
  int dim = 0;
  std::vector<double> rows;
  int size() const { return dim == 0 ? 0 : static_cast<int>(rows.size() / dim); }
  const double* row(int i) const { return rows.data() + static_cast<size_t>(i) * dim; }
  void append(const double* v);
};

// Each row scaled to unit length (a zero row stays zero).
Embeddings l2_normalized(const Embeddings& e);
double cosine(const double* a, const double* b, int dim);

struct SemanticScores {
  int count = 0;   // crops scored
  double r1 = 0;   // % of crops whose text is the most similar of all texts
  double r3 = 0;   // % among the 3 most similar
  double m2t = 0;  // mean (cos(crop, text) + 1) / 2
  double m2m = 0;  // mean (cos(crop, ground-truth motion of the text) + 1) / 2
};

// crops [N, D]; texts [K, D] (the atomic texts); gt_motions [K, D] (one ground-truth motion
// embedding per text); label[i] in [0, K) is crop i's text. The rank of the correct text is the
// number of texts strictly more similar (so a tie counts in the crop's favour).
SemanticScores semantic_scores(const Embeddings& crops, const Embeddings& texts,
                               const Embeddings& gt_motions, const std::vector<int>& label);

// Rank (0 = best) of `correct` among the K rows of `candidates` by cosine to `query`.
int retrieval_rank(const double* query, const Embeddings& candidates, int correct);

// FID+ crop starts (spec §10, intended definition): `count` starts uniform in
// [0, n_frames − crop_frames] from a generator seeded with `seed`; a motion no longer than the
// crop gives `count` zeros (the crop is then the whole motion).
std::vector<int> random_crop_starts(int n_frames, int crop_frames, int count, uint64_t seed);

}  // namespace stmc::eval
