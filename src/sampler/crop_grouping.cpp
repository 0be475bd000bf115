#include "sampler/crop_grouping.h"

#include <algorithm>
#include <limits>

#include "stmc/error.h"

namespace stmc::sampler {

double GroupingStats::waste() const {
  if (padded_frames <= 0) return 0.0;
  return static_cast<double>(padded_frames - real_frames) / static_cast<double>(padded_frames);
}

std::vector<BatchRow> make_rows(const std::vector<int>& lengths, bool with_uncond,
                                const std::vector<bool>& cond_is_uncond) {
  if (!cond_is_uncond.empty() && cond_is_uncond.size() != lengths.size()) {
    throw_internal("make_rows: cond_is_uncond has a different size than lengths");
  }
  std::vector<BatchRow> rows;
  for (size_t k = 0; k < lengths.size(); ++k) {
    if (lengths[k] <= 0) continue;
    rows.push_back({static_cast<int>(k), false, lengths[k]});
    const bool same = !cond_is_uncond.empty() && cond_is_uncond[k];
    if (with_uncond && !same) rows.push_back({static_cast<int>(k), true, lengths[k]});
  }
  return rows;
}

std::vector<ForwardGroup> group_rows(std::vector<BatchRow> rows, const GroupingOptions& options) {
  if (options.max_groups < 1) throw_invalid("grouping: max_groups must be >= 1");
  std::vector<ForwardGroup> groups;
  if (rows.empty()) return groups;
  // Longest first; stable so that equal lengths keep crop order (cond before uncond).
  std::stable_sort(rows.begin(), rows.end(),
                   [](const BatchRow& a, const BatchRow& b) { return a.length > b.length; });
  const int n = static_cast<int>(rows.size());
  int g_max = options.policy == GroupingPolicy::kSingleBatch ? 1 : std::min(options.max_groups, n);

  // cost[g][i]: the fewest padded frames (+ min_saving_frames per extra group) to cover rows
  // [i, n) with g groups. A group starting at sorted row i is padded to rows[i].length.
  const long long kInf = std::numeric_limits<long long>::max() / 4;
  std::vector<std::vector<long long>> cost(g_max + 1, std::vector<long long>(n + 1, kInf));
  std::vector<std::vector<int>> cut(g_max + 1, std::vector<int>(n + 1, n));
  for (int g = 0; g <= g_max; ++g) cost[g][n] = 0;
  for (int g = 1; g <= g_max; ++g) {
    for (int i = n - 1; i >= 0; --i) {
      const long long pad = rows[i].length;
      for (int j = i + 1; j <= n; ++j) {
        // Rows [i, j) form one group; the rest uses at most g - 1 groups (or none if j == n).
        const long long rest = j == n ? 0 : (g > 1 ? cost[g - 1][j] : kInf);
        if (rest >= kInf) continue;
        const long long extra = j == n ? 0 : options.min_saving_frames;
        const long long c = pad * (j - i) + rest + extra;
        if (c < cost[g][i]) {
          cost[g][i] = c;
          cut[g][i] = j;
        }
      }
    }
  }
  int i = 0, g = g_max;
  while (i < n) {
    const int j = cut[g][i];
    // At most max_group_frames padded frames per forward (at least one row).
    const int pad = rows[i].length;
    const bool chunk = options.policy == GroupingPolicy::kByLength && options.max_group_frames > 0;
    const int per = chunk ? std::max(1, options.max_group_frames / std::max(pad, 1)) : j - i;
    for (int k = i; k < j; k += per) {
      ForwardGroup fg;
      fg.rows.assign(rows.begin() + k, rows.begin() + std::min(j, k + per));
      fg.padded_length = rows[k].length;
      groups.push_back(std::move(fg));
    }
    i = j;
    --g;
  }
  return groups;
}

GroupingStats grouping_stats(const std::vector<ForwardGroup>& groups) {
  GroupingStats s;
  for (const ForwardGroup& g : groups) {
    for (const BatchRow& r : g.rows) s.real_frames += r.length;
    s.padded_frames +=
        static_cast<long long>(g.padded_length) * static_cast<long long>(g.rows.size());
  }
  s.forwards = static_cast<int>(groups.size());
  return s;
}

}  // namespace stmc::sampler
