#include "evaluator/evaluator_retrieval.h"

#include <algorithm>
#include <map>
#include <set>

#include "motion/smplrifke.h"

namespace stmc::evaluator {
namespace {

// P(at least one of c correct among the top k of n, random order) = 1 − C(n−c, k)/C(n, k).
double chance_top_k(int n, int c, int k) {
  if (c <= 0) return 0;
  double miss = 1;
  for (int i = 0; i < k && i < n; ++i) miss *= static_cast<double>(n - c - i) / (n - i);
  return 1 - std::max(miss, 0.0);
}

// Rank of the best correct candidate: the number of candidates more similar than it.
int best_rank(const std::vector<double>& sims, const std::set<int>& correct) {
  double best = -1e300;
  for (int c : correct) best = std::max(best, sims[c]);
  int rank = 0;
  for (size_t j = 0; j < sims.size(); ++j)
    if (!correct.count(static_cast<int>(j)) && sims[j] > best) ++rank;
  return rank;
}

}  // namespace

std::string RetrievalReport::markdown() const {
  char b[1024];
  std::snprintf(b, sizeof b,
                "| direction | candidates | R@1 | R@3 | chance R@1 | chance R@3 |\n"
                "|---|---|---|---|---|---|\n"
                "| motion → text | %d atomic texts (%d test clips) | %.1f | %.1f | %.1f | %.1f |\n"
                "| text → motion | %d test clips (%d texts) | %.1f | %.1f | %.1f | %.1f |\n",
                texts, clips, m2t_r1, m2t_r3, m2t_chance_r1, m2t_chance_r3, clips, texts, t2m_r1,
                t2m_r3, t2m_chance_r1, t2m_chance_r3);
  return b;
}

RetrievalReport evaluator_retrieval(const Evaluator& ev, const eval::Benchmark& bench,
                                    const data::ClipIndex& index, const data::FeatureStore& store) {
  RetrievalReport r;
  r.texts = static_cast<int>(bench.texts.size());
  std::map<std::string, int> clip_of;  // "clip@start" -> distinct clip index
  std::vector<std::vector<float>> windows;
  std::vector<std::set<int>> texts_of_clip;
  std::vector<std::set<int>> clips_of_text(bench.texts.size());
  for (size_t k = 0; k < bench.texts.size(); ++k)
    for (const auto& g : bench.texts[k].ground_truth) {
      const std::string key = g.clip + "@" + std::to_string(g.start);
      auto it = clip_of.find(key);
      if (it == clip_of.end()) {
        const data::IndexedClip& c = eval::ground_truth_clip(index, g, "retrieval");
        const float* f = store.row(c.offset + g.start);
        windows.emplace_back(
            f, f + static_cast<size_t>(g.end - g.start) * motion::smplrifke::kNumFeats);
        texts_of_clip.emplace_back();
        it = clip_of.emplace(key, static_cast<int>(windows.size()) - 1).first;
      }
      texts_of_clip[it->second].insert(static_cast<int>(k));
      clips_of_text[k].insert(it->second);
    }
  r.clips = static_cast<int>(windows.size());
  if (r.clips == 0 || r.texts == 0) return r;
  std::vector<std::string> atomic;
  for (const auto& t : bench.texts) atomic.push_back(t.text.text);
  const eval::Embeddings te = ev.embed_texts(atomic);
  const eval::Embeddings me = ev.embed_motions(windows);
  for (int i = 0; i < r.clips; ++i) {
    std::vector<double> sims(r.texts);
    for (int k = 0; k < r.texts; ++k) sims[k] = eval::cosine(me.row(i), te.row(k), te.dim);
    const int rank = best_rank(sims, texts_of_clip[i]);
    r.m2t_r1 += rank < 1, r.m2t_r3 += rank < 3;
    const int c = static_cast<int>(texts_of_clip[i].size());
    r.m2t_chance_r1 += chance_top_k(r.texts, c, 1), r.m2t_chance_r3 += chance_top_k(r.texts, c, 3);
  }
  for (int k = 0; k < r.texts; ++k) {
    std::vector<double> sims(r.clips);
    for (int i = 0; i < r.clips; ++i) sims[i] = eval::cosine(te.row(k), me.row(i), te.dim);
    const int rank = best_rank(sims, clips_of_text[k]);
    r.t2m_r1 += rank < 1, r.t2m_r3 += rank < 3;
    const int c = static_cast<int>(clips_of_text[k].size());
    r.t2m_chance_r1 += chance_top_k(r.clips, c, 1), r.t2m_chance_r3 += chance_top_k(r.clips, c, 3);
  }
  const double nc = 100.0 / r.clips, nt = 100.0 / r.texts;
  r.m2t_r1 *= nc, r.m2t_r3 *= nc, r.m2t_chance_r1 *= nc, r.m2t_chance_r3 *= nc;
  r.t2m_r1 *= nt, r.t2m_r3 *= nt, r.t2m_chance_r1 *= nt, r.t2m_chance_r3 *= nt;
  return r;
}

}  // namespace stmc::evaluator
