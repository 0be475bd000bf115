// Tie breakers of the SINC heuristic (spec §2 "Randomness"; docs/timeline-format.md "Ties").
#include "core/py_random.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"

namespace stmc {

PythonTieBreaker::PythonTieBreaker(int64_t seed) : rng_(std::make_unique<core::PyRandom>(seed)) {}
PythonTieBreaker::~PythonTieBreaker() = default;

void PythonTieBreaker::shuffle(std::vector<int>& candidates) {
  rng_->shuffle(candidates);
}

std::unique_ptr<TieBreaker> make_tie_breaker(TieRule rule, int64_t seed) {
  if (rule == TieRule::kLowestIndex) return std::make_unique<LowestIndexTieBreaker>();
  return std::make_unique<PythonTieBreaker>(seed);
}

}  // namespace stmc
