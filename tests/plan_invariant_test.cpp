// Plan invariants on a few thousand random valid timelines (STMC and SINC, random l incl. odd
// and 0): every body part has net weight 1 at every frame, crops fit their batch elements, the
// per-body-part timelines cover [0, max_t) without gaps. Timelines the reference would reject
// must be rejected with a message naming a line.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <regex>

#include "plan_test_util.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"
#include "stmc/timeline.h"

namespace stmc {
namespace {

::testing::AssertionResult structurally_sound(const Plan& p) {
  const size_t n_texts = p.original.size();
  if (p.all_intervals.size() != n_texts + static_cast<size_t>(p.n_uncond) ||
      p.lengths.size() != p.all_intervals.size() || p.texts.size() != p.all_intervals.size()) {
    return ::testing::AssertionFailure() << "batch sizes disagree";
  }
  for (size_t k = 0; k < p.all_intervals.size(); ++k) {
    const FrameSpan& s = p.all_intervals[k];
    if (s.start < 0 || s.end > p.max_t || s.length() != p.lengths[k] || s.length() < 0) {
      return ::testing::AssertionFailure() << "crop " << k << " out of [0, max_t]";
    }
  }
  const auto check_crops = [&](const PerBodyPart<std::vector<CropInfo>>& m,
                               bool trans) -> ::testing::AssertionResult {
    for (int bp = 0; bp < kNumBodyParts; ++bp) {
      for (const CropInfo& c : m[bp]) {
        const bool index_ok =
            trans ? c.index >= static_cast<int>(n_texts) : c.index < static_cast<int>(n_texts);
        if (!index_ok || c.out.length() != c.crop.length() || c.crop.start < 0 || c.out.start < 0 ||
            c.out.end > p.max_t) {
          return ::testing::AssertionFailure() << "bad crop info for " << kBodyPartNames[bp];
        }
        if (c.index < static_cast<int>(p.lengths.size()) &&
            c.crop.end > p.lengths[static_cast<size_t>(c.index)]) {
          return ::testing::AssertionFailure() << "crop beyond its batch element";
        }
      }
    }
    return ::testing::AssertionSuccess();
  };
  if (auto r = check_crops(p.bp_info, false); !r) return r;
  if (auto r = check_crops(p.bp_trans_info_lerp, true); !r) return r;
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    int t = 0;
    for (const BpSegment& s : p.original_bp_timeline[bp]) {
      if (s.span.start != t || s.span.end <= s.span.start)
        return ::testing::AssertionFailure() << "bp timeline gap";
      t = s.span.end;
    }
    if (t != p.max_t) return ::testing::AssertionFailure() << "bp timeline ends at " << t;
  }
  return ::testing::AssertionSuccess();
}

// A random timeline in the text format: a base track of consecutive texts, then overlays.
std::string random_timeline(std::mt19937& rng) {
  std::uniform_int_distribution<int> n_base(1, 4), n_over(0, 4), dur_cs(15, 600), parts(0, 31);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto time_str = [&](double cs) {
    // Mostly 2-decimal times as in MTT; sometimes arbitrary values to exercise truncation.
    if (u(rng) < 0.7)
      return std::to_string(static_cast<int>(cs) / 100) + "." +
             (static_cast<int>(cs) % 100 < 10 ? "0" : "") +
             std::to_string(static_cast<int>(cs) % 100);
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.6f", cs / 100.0);
    return std::string(buf);
  };
  const auto parts_str = [&](int mask) {
    std::string s;
    for (int bp = 0; bp < kNumBodyParts; ++bp) {
      if (mask & (1 << bp)) s += std::string(" # ") + std::string(kBodyPartNames[bp]);
    }
    return s;
  };
  std::string out;
  double t = 0;
  const int nb = n_base(rng);
  for (int i = 0; i < nb; ++i) {
    const double d = dur_cs(rng);
    int mask = parts(rng);
    if (u(rng) < 0.6) mask |= 1 << static_cast<int>(BodyPart::kLegs);
    out += "base" + std::to_string(i) + " # " + time_str(t) + " # " + time_str(t + d) +
           parts_str(mask) + "\n";
    t += d;
  }
  const int no = n_over(rng);
  for (int i = 0; i < no; ++i) {
    const double a = u(rng) * t;
    const double b = a + (t - a) * (0.05 + 0.95 * u(rng));
    int mask = parts(rng);
    if (mask == 0) mask = 1 << std::uniform_int_distribution<int>(0, 4)(rng);
    out += "over" + std::to_string(i) + " # " + time_str(a) + " # " + time_str(b) +
           parts_str(mask) + "\n";
  }
  return out;
}

TEST(PlanInvariant, RandomTimelines) {
  std::mt19937 rng(20240117u);
  PythonTieBreaker ties(7);
  int n_plans = 0, n_rejected = 0, n_ties = 0, n_alternatives = 0;
  const std::regex names_line(":[0-9]+: |\\(line [0-9]+\\)");
  for (int k = 0; k < 3000; ++k) {
    const std::string content = random_timeline(rng);
    const int l = std::uniform_int_distribution<int>(0, 30)(rng);
    const bool sinc = k % 5 == 4;
    const PlanOptions opt =
        sinc ? PlanOptions::sinc((l + 0.5) / 20.0) : PlanOptions::stmc((l + 0.5) / 20.0);
    std::vector<Timeline> tls;
    ASSERT_NO_THROW(tls = parse_timelines(content, "r.txt")) << content;
    Plan p;
    try {
      p = build_plan(tls[0], opt, ties);
    } catch (const Error& e) {
      ASSERT_EQ(e.code(), ErrorCode::kInvalidInput) << e.what();
      EXPECT_TRUE(std::regex_search(e.what(), names_line)) << e.what();
      ++n_rejected;
      continue;
    }
    ASSERT_EQ(p.overlap_frames, l);
    EXPECT_TRUE(structurally_sound(p)) << content;
    EXPECT_TRUE(test::net_weight_one(p)) << content << "l=" << l << (sinc ? " sinc" : " stmc");
    if (p.tie) {
      ++n_ties;
      for (const auto& alt : p.alternatives) {
        EXPECT_TRUE(test::net_weight_one(alt.plan)) << content;
        ++n_alternatives;
      }
    }
    ++n_plans;
  }
  EXPECT_GT(n_plans, 2000);
  std::printf(
      "[ random  ] %d random timelines planned with net weight 1 (%d with ties, %d alternatives "
      "checked); %d rejected with a line-naming reason\n",
      n_plans, n_ties, n_alternatives, n_rejected);
}

}  // namespace
}  // namespace stmc
