// Editing (docs/editing.md) with the tiny random model: kept frames byte for byte in every mode
// and sampler (joints, rotations, BVH lines), inpainting in the sampler, bad edits and
// constraints rejected before any denoising, keyframes, waypoints and loops.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/file_util.h"
#include "engine/constraints.h"
#include "motion/motion_edit.h"
#include "motion/rest_pose.h"
#include "motion/smplrifke.h"
#include "sampler/timeline_sampler.h"
#include "sampler_fixtures.h"
#include "stmc/cleanup.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "test_support.h"
#include "tiny_model.h"

using namespace stmc;

namespace {

const char* kTimeline =
    "walk in a circle # 0.0 # 3.0 # legs\n"
    "wave the right hand # 1.0 # 2.0 # right arm\n";

std::string tiny_model_path() {
  static const std::string path = test::make_tiny_model(
      {"", "walk in a circle", "wave the right hand", "walk in a circle while wave the right hand",
       "walk in a circle and then wave the right hand"},
      "edit_model");
  return path;
}

Timeline timeline() {
  return parse_timelines(kTimeline, "test.txt").at(0);
}

// The MOTION lines of a BVH text (one per frame).
std::vector<std::string> bvh_frames(const std::string& bvh, std::string* header) {
  std::istringstream in(bvh);
  std::vector<std::string> out;
  std::string line;
  bool motion = false;
  int skip = 0;
  while (std::getline(in, line)) {
    if (!motion) {
      *header += line + "\n";
      if (line == "MOTION") motion = true, skip = 2;
      continue;
    }
    if (skip > 0) {
      --skip;
      continue;
    }
    out.push_back(line);
  }
  return out;
}

bool same_frame(const Motion& a, const Motion& b, int t) {
  const auto eq = [t](const std::vector<double>& x, const std::vector<double>& y, size_t n) {
    return std::equal(x.begin() + t * n, x.begin() + (t + 1) * n, y.begin() + t * n);
  };
  return eq(a.poses, b.poses, kNumBodyJoints * 3) && eq(a.trans, b.trans, 3) &&
         eq(a.joints, b.joints, kNumJoints * 3);
}

std::shared_ptr<const Motion> saved_base(Engine& engine, const std::string& ext) {
  GenerateOptions o;
  o.seed = 11;
  const Motion m = engine.generate(timeline(), o);
  const std::string path = test::temp_dir("edit_base") + "/base." + ext;
  save_motion_files(m, {path});
  return std::make_shared<const Motion>(load_motion_file(path));
}

}  // namespace

TEST(Edit, KeptFramesAreTheBaseByteForByteInEveryModeAndSampler) {
  Engine engine = Engine::load(tiny_model_path());
  // The base as read back from the formats stmc writes (npz: float64; motion JSON: 1e-6).
  for (const char* ext : {"npz", "json"}) {
    const auto base = saved_base(engine, ext);
    ASSERT_EQ(base->n_frames, 60);
    std::string base_header;
    const std::vector<std::string> base_bvh =
        bvh_frames(serialize_motion(*base, "bvh", "base", nullptr), &base_header);
    for (const char* mode : {"stmc", "sinc", "sinc-lerp", "onetext", "singletrack"}) {
      for (const char* sampler : {"ddpm", "ddim", "ddim-own"}) {
        if (std::string(mode) == "onetext") continue;  // its timeline is shorter than the base
        const bool own = std::string(sampler) == "ddim-own";  // STMC's own crop context
        if (own && std::string(mode) != "stmc") continue;
        GenerateOptions o;
        o.mode = parse_generation_mode(mode);
        o.sampler = parse_sampler_kind(own ? "ddim" : sampler);
        if (own) o.context = CropContext::kOwn;
        if (std::string(sampler) != "ddpm") o.steps = 4;
        o.seed = 12;
        o.edit_base = base;
        o.regenerate = parse_edit_windows("1.0-1.6, 2.5-2.8", timeline());
        GenerateStats stats;
        const Motion m = engine.generate(timeline(), o, &stats);
        ASSERT_EQ(m.n_frames, 60);
        const std::string what = std::string(ext) + " " + mode + " " + sampler;
        int changed = 0;
        for (int t = 0; t < 60; ++t) {
          const bool edited = (t >= 20 && t < 32) || (t >= 50 && t < 56);
          if (!edited) {
            EXPECT_TRUE(same_frame(m, *base, t)) << what << " frame " << t;
          }
          if (edited && !same_frame(m, *base, t)) ++changed;
        }
        EXPECT_GT(changed, 10) << what;
        ASSERT_EQ(stats.constraints.size(), 1u);
        EXPECT_EQ(stats.constraints[0].regenerated.size(), 2u);
        // Exported on the base's skeleton: the header and the kept frames' lines are the base's.
        std::string header;
        const std::vector<std::string> bvh =
            bvh_frames(serialize_motion(m, "bvh", "edit", nullptr, base.get()), &header);
        EXPECT_EQ(header, base_header) << what;
        ASSERT_EQ(bvh.size(), base_bvh.size());
        for (int t = 0; t < 60; ++t) {
          const bool edited = (t >= 20 && t < 32) || (t >= 50 && t < 56);
          if (!edited) {
            EXPECT_EQ(bvh[t], base_bvh[t]) << what << " BVH frame " << t;
          }
        }
      }
    }
  }
}

TEST(Edit, ImputedFeaturesAreExactAndZeroWeightChangesNothing) {
  // Sampler level, normalized features: weight 1 gives the known values exactly in the result
  // (every mode and solver); an all-zero weight gives the run without imputation bit for bit.
  const sampler::BodyPartFeatures features = test::load_bp_features();
  for (const bool sinc : {false, true}) {
    const Plan plan = sinc ? test::circle_arms_sinc_plan() : test::circle_arms_plan();
    const int n = sinc ? 2 : 4;
    std::vector<float> conds;
    for (int k = 0; k < n; ++k) conds.push_back(0.1f * k);
    const sampler::CropTexts texts = test::constant_texts(conds, -0.2f);
    for (const auto solver : {sampler::Solver::kDdpm, sampler::Solver::kDdim}) {
      const auto schedule = sampler::NoiseSchedule::cosine(8);
      sampler::SamplerOptions so;
      so.mode = sinc ? sampler::SamplingMode::kSincLerp : sampler::SamplingMode::kStmc;
      so.solver = solver;
      so.ddim_steps = solver == sampler::Solver::kDdim ? 3 : 0;
      test::MixingDenoiser den;
      sampler::GaussianNoise noise_a(5);
      const sampler::SampleResult plain =
          sampler::sample_timelines(den, schedule, {plan}, texts, features, noise_a, so);

      torch::manual_seed(3);
      sampler::GaussianNoise imp_noise(9);
      so.imputation.known = torch::randn({1, 160, 205});
      so.imputation.weight = torch::zeros({1, 160, 205});
      so.imputation.noise = &imp_noise;
      sampler::GaussianNoise noise_b(5);
      const sampler::SampleResult zero =
          sampler::sample_timelines(den, schedule, {plan}, texts, features, noise_b, so);
      EXPECT_TRUE(torch::equal(zero.x0, plain.x0));

      so.imputation.weight.narrow(1, 0, 30).fill_(1.0f);
      so.imputation.weight.narrow(1, 140, 20).fill_(1.0f);
      sampler::GaussianNoise noise_c(5);
      const sampler::SampleResult held =
          sampler::sample_timelines(den, schedule, {plan}, texts, features, noise_c, so);
      EXPECT_TRUE(torch::equal(held.x0.narrow(1, 0, 30), so.imputation.known.narrow(1, 0, 30)));
      EXPECT_TRUE(torch::equal(held.x0.narrow(1, 140, 20), so.imputation.known.narrow(1, 140, 20)));
      EXPECT_FALSE(torch::equal(held.x0.narrow(1, 30, 110), plain.x0.narrow(1, 30, 110)));
    }
  }
}

TEST(Edit, WindowsParseFromTimesAndTrackIntervals) {
  const Timeline tl = timeline();
  const auto w = parse_edit_windows("0.5-1.25,1:0, 0:0", tl);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_DOUBLE_EQ(w[0].start, 0.5);
  EXPECT_DOUBLE_EQ(w[0].end, 1.25);
  EXPECT_DOUBLE_EQ(w[1].start, 1.0);  // track 1 interval 0: the wave
  EXPECT_DOUBLE_EQ(w[1].end, 2.0);
  EXPECT_DOUBLE_EQ(w[2].end, 3.0);
  for (const char* bad : {"", "2", "3-1", "a-b", "1:5", "7:0", "1-2,,"}) {
    try {
      parse_edit_windows(bad, tl);
      ADD_FAILURE() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("regenerate: item"), std::string::npos) << e.what();
    }
  }
}

TEST(Edit, BadEditsAndConstraintsAreRejectedBeforeDenoising) {
  Engine engine = Engine::load(tiny_model_path());
  const auto base = saved_base(engine, "npz");
  const auto expect_error = [&](const Timeline& tl, GenerateOptions o, const std::string& field) {
    int steps = 0;
    o.progress = [&](int, int) { ++steps; };
    try {
      engine.generate(tl, o);
      ADD_FAILURE() << "accepted; expected an error naming " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
    EXPECT_EQ(steps, 0) << field;
  };
  GenerateOptions o;
  o.edit_base = base;
  o.regenerate = {{4.0, 5.0}};
  expect_error(timeline(), o, "regenerate: window 1");
  o.regenerate = {};
  expect_error(timeline(), o, "regenerate: no window");
  o.edit_base = nullptr;
  o.regenerate = {{1.0, 2.0}};
  expect_error(timeline(), o, "regenerate: there is no base motion");
  // A base longer than the timeline.
  o.edit_base = base;
  const Timeline short_tl = parse_timelines("walk in a circle # 0.0 # 2.0 # legs\n", "s.txt")[0];
  expect_error(short_tl, o, "edit: the base motion has");

  const std::string head = R"({"tracks": [{"intervals": [{"text": "walk in a circle", "start": 0,
      "end": 3, "bodyparts": ["legs"]}]}], )";
  const auto json_tl = [&](const std::string& rest) {
    return parse_timelines(head + rest + "}", "c.json").at(0);
  };
  GenerateOptions plain;
  // A keyframe outside the regenerated windows of an edit.
  Timeline kf = json_tl(R"("constraints": {"keyframes": [{"time": 0.5, "rotations": )"
                        R"([[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],)"
                        R"([0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],)"
                        R"([0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]}]})");
  GenerateOptions ed;
  ed.edit_base = base;
  ed.regenerate = {{1.0, 2.0}};
  expect_error(kf, ed, "c.json: constraints.keyframes[0]");
  // Waypoints faster than 10 m/s, in SINC mode, and a missing pose file.
  expect_error(json_tl(R"("constraints": {"waypoints": [{"time": 1.0, "x": 20, "y": 0}]})"), plain,
               "c.json: constraints.waypoints[0]: reaching it from the start takes 20 m/s");
  GenerateOptions sinc;
  sinc.mode = GenerationMode::kSinc;
  expect_error(json_tl(R"("loop": true)"), sinc, "loops and waypoints need mode stmc");
  expect_error(json_tl(R"("constraints": {"keyframes": [{"time": 1, "motion": "/no/such.json"}]})"),
               plain, "/no/such.json");

  // Field-level errors of the timeline reader.
  const auto expect_parse_error = [&](const std::string& rest, const std::string& field) {
    try {
      json_tl(rest);
      ADD_FAILURE() << rest;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_parse_error(R"("loop": 1)", "c.json: loop: must be true or false");
  expect_parse_error(R"("constraints": {"pins": []})", "c.json: constraints: unknown key");
  expect_parse_error(R"("constraints": {"waypoints": [{"time": 1, "x": 1}]})",
                     "constraints.waypoints[0]: missing key \"y\"");
  expect_parse_error(R"("constraints": {"keyframes": [{"time": 1}]})",
                     "constraints.keyframes[0]: give the pose either");
  expect_parse_error(R"("constraints": {"keyframes": [{"time": 1, "rotations": [[0,0]]}]})",
                     "constraints.keyframes[0].rotations");
  expect_parse_error(R"("constraints": {"keyframes": [{"time": 1, "motion": "a.json",
      "bodyparts": ["tail"]}]})",
                     "constraints.keyframes[0].bodyparts[0]");
}

// A motion with user waypoints is cleaned up with max_hold_shift raised to
// GenerateOptions::waypoint_hold_shift (the waypoints move the pelvis off the legs' path); an
// edit's window ends alone (anchors) and free timelines keep cleanup_options' value. The
// shipped model (10 DDIM steps): its walks have foot contacts for the holds to act on.
TEST(Edit, UserWaypointsHoldTheFeetThroughTheirOwnShift) {
  Engine engine = Engine::load(test::source_dir() + "/models/stmc-small.safetensors");
  const std::string dir = test::temp_dir("edit_hold_shift");
  const std::string walk =
      R"({"tracks": [{"intervals": [{"text": "walk forward", "start": 0, "end": 4,
          "bodyparts": ["left arm", "right arm", "legs", "spine", "head"]}]}])";
  core::write_file_atomic(dir + "/free.json", walk + "}");
  const Timeline free_tl = read_timelines_file(dir + "/free.json").at(0);
  GenerateOptions raw;
  raw.seed = 3;
  raw.steps = 10;
  raw.sampler = SamplerKind::kDdim;
  raw.cleanup = false;
  // The waypoint: the free walk's pelvis at 2 s, moved 0.4 m sideways.
  const Motion free_walk = engine.generate(free_tl, raw);
  std::ostringstream wp;
  wp << walk << R"(, "constraints": {"waypoints": [{"time": 2.0, "x": )"
     << free_walk.trans[40 * 3] + 0.4 << R"(, "y": )" << free_walk.trans[40 * 3 + 1] << "}]}}";
  core::write_file_atomic(dir + "/w.json", wp.str());
  const Timeline tl = read_timelines_file(dir + "/w.json").at(0);
  const Motion decoded = engine.generate(tl, raw);
  const auto cleaned = [&](double shift) {
    Motion m = decoded;
    CleanupOptions co = raw.cleanup_options;
    co.max_hold_shift = shift;
    clean_motion(m, co);
    return m;
  };
  const Motion narrow = cleaned(0.0), wide = cleaned(0.3);
  // The two holds differ on this motion, so the comparisons below can fail.
  ASSERT_NE(narrow.joints, wide.joints);
  for (const double shift : {0.0, 0.3}) {
    GenerateOptions o = raw;
    o.cleanup = true;
    o.cleanup_options.max_hold_shift = 0.0;
    o.waypoint_hold_shift = shift;
    EXPECT_EQ(engine.generate(tl, o).joints, (shift > 0 ? wide : narrow).joints) << shift;
  }
  // The user's larger max_hold_shift is not lowered.
  {
    GenerateOptions o = raw;
    o.cleanup = true;
    o.cleanup_options.max_hold_shift = 0.3;
    o.waypoint_hold_shift = 0.0;
    EXPECT_EQ(engine.generate(tl, o).joints, wide.joints);
  }
  // Out of range: refused naming the field, before any denoising.
  {
    GenerateOptions o = raw;
    o.waypoint_hold_shift = 0.6;
    try {
      engine.generate(tl, o);
      ADD_FAILURE() << "waypoint_hold_shift 0.6 was accepted";
    } catch (const OptionError& e) {
      EXPECT_EQ(e.field(), "waypoint_hold_shift");
    }
  }
  // No user waypoint (a free timeline; an edit, whose window ends are anchors): no effect,
  // where the clean-up's own value does change the motion.
  GenerateOptions cleaned_free = raw;
  cleaned_free.cleanup = true;
  save_motion_files(engine.generate(free_tl, cleaned_free), {dir + "/base.npz"});
  const auto base = std::make_shared<const Motion>(load_motion_file(dir + "/base.npz"));
  for (const bool edit : {false, true}) {
    GenerateOptions a = cleaned_free;
    a.seed = 4;
    if (edit) {
      a.edit_base = base;
      a.regenerate = parse_edit_windows("1.0-2.5", free_tl);
    }
    a.cleanup_options.max_hold_shift = 0.0;
    GenerateOptions b = a, c = a;
    a.waypoint_hold_shift = 0.0;
    b.waypoint_hold_shift = 0.3;
    c.cleanup_options.max_hold_shift = 0.3;
    const Motion ma = engine.generate(free_tl, a);
    EXPECT_EQ(ma.joints, engine.generate(free_tl, b).joints) << edit;
    EXPECT_NE(ma.joints, engine.generate(free_tl, c).joints) << edit;
  }
}

TEST(Edit, ContinuesAShorterBase) {
  Engine engine = Engine::load(tiny_model_path());
  GenerateOptions o;
  o.seed = 2;
  const Timeline short_tl = parse_timelines("walk in a circle # 0.0 # 2.0 # legs\n", "s.txt")[0];
  auto base = std::make_shared<const Motion>(engine.generate(short_tl, o));
  o.edit_base = base;
  o.seed = 3;
  const Motion m = engine.generate(timeline(), o);  // no windows: only the frames after 2 s
  ASSERT_EQ(m.n_frames, 60);
  for (int t = 0; t < 40; ++t) EXPECT_TRUE(same_frame(m, *base, t)) << t;
}

TEST(Edit, KeyframeWaypointAndLoopConstraintsAreMet) {
  Engine engine = Engine::load(tiny_model_path());
  GenerateOptions o;
  o.seed = 5;
  o.cleanup = false;  // the constraints as sampled; the clean-up's effect is in docs/results.md
  const Motion free = engine.generate(timeline(), o);
  const std::string dir = test::temp_dir("edit_constraints");
  save_motion_files(free, {dir + "/pose.npz"});
  const std::string tl_text = R"({"tracks": [{"intervals": [
      {"text": "walk in a circle", "start": 0, "end": 3, "bodyparts": ["legs"]},
      {"text": "wave the right hand", "start": 1, "end": 2, "bodyparts": ["right arm"]}]}],
    "constraints": {
      "keyframes": [{"time": 1.5, "bodyparts": ["right arm"], "motion": "pose.npz", "frame": 5}],
      "waypoints": [{"time": 1.0, "x": 0.5, "y": 0.2}, {"time": 2.5, "x": 1.0, "y": -0.5,
                     "heading": 90}]}})";
  core::write_file_atomic(dir + "/c.json", tl_text);
  const Timeline tl = read_timelines_file(dir + "/c.json").at(0);
  ASSERT_EQ(tl.keyframes.size(), 1u);
  EXPECT_EQ(tl.keyframes[0].motion, dir + "/pose.npz");  // next to the timeline file
  // Without the constraints the random model's root goes elsewhere: the test can fail.
  const Motion none = engine.generate(timeline(), o);
  const double free_miss = std::hypot(none.trans[20 * 3] - 0.5, none.trans[20 * 3 + 1] - 0.2);
  EXPECT_GT(free_miss, 0.05);
  for (const auto method :
       {WaypointMethod::kProjection, WaypointMethod::kGradient, WaypointMethod::kReconstruction}) {
    o.waypoint_method = method;
    GenerateStats stats;
    const Motion m = engine.generate(tl, o, &stats);
    const ConstraintReport& r = stats.constraints.at(0);
    ASSERT_EQ(r.keyframe_error_m.size(), 1u);
    EXPECT_LT(r.keyframe_error_m[0], 1e-6);
    ASSERT_EQ(r.waypoint_error_m.size(), 2u);
    // The gradient steps only approach the waypoints (docs/editing.md); the projection is exact.
    // Reconstruction ends with the projection, so it is exact too.
    const bool exact = method != WaypointMethod::kGradient;
    const double tol = exact ? 1e-4 : 0.5 * free_miss;
    EXPECT_LT(r.waypoint_error_m[0], tol);
    if (exact) {
      EXPECT_LT(r.waypoint_error_m[1], tol);
    }
    EXPECT_NEAR(m.trans[20 * 3], 0.5, tol);
    // The heading at the second waypoint (exact methods only: the gradient's is approximate).
    if (exact) {
      const double want = motion::smplrifke::kExtractJointsFirstAngle + M_PI / 2;
      EXPECT_NEAR(std::remainder(motion::motion_heading(m, 50) - want, 2 * M_PI), 0.0, 1e-4);
    }
  }
  // With the clean-up (the default): a whole-body keyframe's joints stay within 2 cm
  // (root-relative), because the clean-up takes the keyframe's skeleton and its pose is
  // restored; the clean-up's own skeleton and smoothing would move them (docs/results.md).
  {
    const std::string whole = R"({"tracks": [{"intervals": [
        {"text": "walk in a circle", "start": 0, "end": 3, "bodyparts": ["legs"]}]}],
      "constraints": {"keyframes": [{"time": 1.5, "motion": "clean.npz", "frame": 5}]}})";
    core::write_file_atomic(dir + "/w.json", whole);
    // The pose from a cleaned motion: its joints are its rotations on its skeleton (a decoded
    // one's are not, and no skeleton reaches them).
    GenerateOptions src = o;
    src.cleanup = true;
    const Motion clean = engine.generate(timeline(), src);
    save_motion_files(clean, {dir + "/clean.npz"});
    const Timeline wtl = read_timelines_file(dir + "/w.json").at(0);
    GenerateOptions c = o;
    c.cleanup = true;
    GenerateStats stats;
    const Motion m = engine.generate(wtl, c, &stats);
    const ConstraintReport& r = stats.constraints.at(0);
    ASSERT_EQ(r.keyframe_error_m.size(), 1u);
    EXPECT_LT(r.keyframe_error_m[0], 0.02);
    ASSERT_EQ(stats.cleanup.size(), 1u);
    EXPECT_TRUE(stats.cleanup[0].one_skeleton);
    // The skeleton is the keyframe's (the pose file's medians), on every frame.
    const auto want = motion::median_bone_lengths(clean.joints, clean.n_frames);
    const auto got = motion::median_bone_lengths(m.joints, m.n_frames);
    for (int j = 1; j < kNumJoints; ++j) EXPECT_NEAR(got[j], want[j], 1e-6) << "bone " << j;
    // A keyframe of one body part: its joints are where the pose has them, root-relative,
    // because the spine above the pelvis (and, for the legs and spine, the pelvis's tilt)
    // turns to the pose's; the rest of the body keeps the model's pose away from the keyframe.
    for (const char* part : {"left arm", "right arm", "legs", "spine", "head"}) {
      const std::string one = R"({"tracks": [{"intervals": [
          {"text": "walk in a circle", "start": 0, "end": 3, "bodyparts": ["legs"]}]}],
        "constraints": {"keyframes": [{"time": 1.5, "motion": "clean.npz", "frame": 5,
                                       "bodyparts": [")" +
                              std::string(part) + R"("]}]}})";
      core::write_file_atomic(dir + "/p.json", one);
      GenerateStats ps;
      const Motion pm = engine.generate(read_timelines_file(dir + "/p.json").at(0), c, &ps);
      ASSERT_EQ(ps.constraints.at(0).keyframe_error_m.size(), 1u);
      EXPECT_LT(ps.constraints[0].keyframe_error_m[0], 0.02) << part;
      EXPECT_EQ(pm.n_frames, 60);
    }
  }
  // A loop: the last frame is closer to the first than without the wrap crop.
  const auto gap = [](const Motion& m) {
    const std::vector<double> f = motion::smplrifke::encode(m);
    const size_t F = motion::smplrifke::kNumFeats, last = (m.n_frames - 1) * F;
    double d = 0;
    for (size_t k = motion::smplrifke::kLocalJoints; k < F; ++k) d += std::abs(f[last + k] - f[k]);
    return d;
  };
  Timeline looped = timeline();
  looped.loop = true;
  const Motion lm = engine.generate(looped, o);
  EXPECT_FALSE(lm.joints == none.joints);
  EXPECT_LT(gap(lm), gap(none));
}
