#include "data/dataset_builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "data/clip_labels.h"
#include "io/safetensors.h"
#include "motion/kinematics.h"
#include "motion/skeleton.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;

namespace {

std::vector<double> golden_rest() {
  return io::SafeTensors::load(test::golden_path("repr_c0.safetensors"))
      .get("rest_joints")
      .to_f64();
}

// A Bandai-skeleton source (Y-up, cm) of a figure walking forward (-Y) while raising its left
// wrist; the path's digits pick the length and speed so that clips differ.
data::SourceMotion synthetic_bandai(const std::string& path, const std::vector<double>& rest) {
  const int n = 45 + 3 * static_cast<int>(path.back() - '0');  // 1.5 s .. 2.4 s at 30 fps
  std::vector<double> poses(static_cast<size_t>(n) * 66, 0.0),
      transl(static_cast<size_t>(n) * 3, 0.0);
  // A path with "still" in it: the figure stands and raises the arm with an eased start and
  // stop, so both ends are at rest (the --pad-short test).
  const bool still = path.find("still") != std::string::npos;
  for (int t = 0; t < n; ++t) {
    const double u = static_cast<double>(t) / (n - 1), ease = u * u * (3 - 2 * u);
    poses[t * 66 + 16 * 3 + 1] = still ? -1.2 * ease : -1.2 * t / n;  // left shoulder up
    poses[t * 66 + 1 * 3 + 0] = still ? 0 : 0.3 * std::sin(0.3 * t);
    poses[t * 66 + 2 * 3 + 0] = still ? 0 : -0.3 * std::sin(0.3 * t);
    transl[t * 3 + 1] = still ? 0 : -0.04 * t;
    transl[t * 3 + 2] = 1.0;
  }
  const auto j = motion::forward_kinematics(poses, transl, rest, n);
  const auto& table = data::retarget_table("bandai");
  data::SourceMotion s;
  s.n_frames = n;
  s.fps = 30;
  std::vector<std::pair<std::string, int>> names;  // source name -> SMPL joint
  for (int k = 0; k < kNumJoints; ++k)
    if (table.joints[k].chain.size() == 1) names.push_back({table.joints[k].chain[0], k});
  // Spine chain Hips, Spine, Chest, Neck on SMPL pelvis, spine1, spine3, neck.
  names.push_back({"Spine", 3});
  names.push_back({"Chest", 9});
  for (const auto& nm : names) s.joint_names.push_back(nm.first);
  for (int t = 0; t < n; ++t)
    for (const auto& nm : names) {
      const double* p = &j[(static_cast<size_t>(t) * kNumJoints + nm.second) * 3];
      s.positions.push_back(100 * p[0]);
      s.positions.push_back(100 * p[2]);
      s.positions.push_back(-100 * p[1]);
    }
  return s;
}

std::vector<data::ClipSource> synthetic_clips(int n) {
  std::vector<data::ClipSource> v;
  for (int i = 0; i < n; ++i) {
    const std::string stem = "dataset-2_raise-up-left-hand_happy_" + std::to_string(100 + i);
    v.push_back({"bandai/" + stem, "bandai", "/nowhere/" + stem + std::to_string(i % 10), "bandai",
                 data::bandai_label(stem)});
  }
  return v;
}

}  // namespace

TEST(DatasetBuilder, MirrorCaptionSwapsSides) {
  const data::Caption c{"a person turns left clockwise, then raises the left arm",
                        body_part_bit(BodyPart::kLeftArm) | body_part_bit(BodyPart::kLegs)};
  const auto m = data::mirror_caption(c);
  EXPECT_EQ(m.text, "a person turns right counterclockwise, then raises the right arm");
  EXPECT_EQ(m.parts, body_part_bit(BodyPart::kRightArm) | body_part_bit(BodyPart::kLegs));
  EXPECT_EQ(data::mirror_caption(m).text, c.text);
}

TEST(DatasetBuilder, SplitIsByClipAndStable) {
  int test = 0, val = 0;
  for (int i = 0; i < 2000; ++i) {
    const std::string id = "x/" + std::to_string(i);
    const auto s = data::split_of(id, 0.05, 0.05);
    EXPECT_EQ(s, data::split_of(id, 0.05, 0.05));
    test += s == "test";
    val += s == "val";
  }
  EXPECT_NEAR(test, 100, 40);
  EXPECT_NEAR(val, 100, 40);
}

TEST(DatasetBuilder, WritesFeaturesIndexStatsAndSplits) {
  const auto rest = golden_rest();
  const std::string out = test::temp_dir("dataset_build");
  data::DatasetBuildOptions o;
  o.out_dir = out;
  o.rest_joints = rest;
  o.captions_per_clip = 4;
  o.val_fraction = 0.2;
  o.test_fraction = 0.2;
  o.thin_action_clips = 0;
  const auto clips = synthetic_clips(20);
  int calls = 0;
  const auto sum = data::build_dataset(
      clips, o, [&](const std::string& p) { return synthetic_bandai(p, rest); },
      [&](int, int, const std::string&) { ++calls; });
  EXPECT_GT(calls, 20);
  EXPECT_EQ(sum.source_clips, 20);
  EXPECT_EQ(sum.clips, 40);
  EXPECT_GT(sum.split_clips.at("test"), 0);
  EXPECT_GT(sum.split_clips.at("train"), 0);
  // The synthetic figure walks forward and raises its left hand.
  const auto& a = sum.actions.at("raise (left)");
  EXPECT_EQ(a.clips, 20);
  EXPECT_GT(a.forward_speed, 0.5);
  EXPECT_EQ(sum.quality.at("bandai").upright_fraction, 1.0);
  EXPECT_LT(sum.quality.at("bandai").bone_std_max, 1e-6);

  const auto index = nlohmann::json::parse(core::read_file(out + "/index.json"));
  const auto feats = io::SafeTensors::load(out + "/features.safetensors").get("features");
  ASSERT_EQ(feats.shape.size(), 2u);
  EXPECT_EQ(feats.shape[1], 205);
  EXPECT_EQ(feats.shape[0], index["n_frames"].get<int64_t>());
  const auto f = feats.to_f64();
  std::map<std::string, std::string> split_of_source;
  std::vector<double> train_rows;
  int64_t expect_offset = 0;
  for (const auto& c : index["clips"]) {
    EXPECT_EQ(c["offset"].get<int64_t>(), expect_offset);
    expect_offset += c["n_frames"].get<int64_t>();
    const std::string src = c["source_clip"];
    const std::string split = c["split"];
    if (split_of_source.count(src)) {
      EXPECT_EQ(split_of_source[src], split) << "mirror in another split";
    }
    split_of_source[src] = split;
    const bool mirrored = c["mirrored"];
    for (const auto& cap : c["captions"]) {
      const std::string text = cap["text"];
      const auto parts = cap["parts"];
      ASSERT_EQ(parts.size(), 1u) << text;
      EXPECT_EQ(parts[0], mirrored ? "right arm" : "left arm") << text;
      EXPECT_NE(text.find(mirrored ? "right" : "left"), std::string::npos) << text;
    }
    if (split == "train") {
      const int64_t o0 = c["offset"], n = c["n_frames"];
      train_rows.insert(train_rows.end(), f.begin() + o0 * 205, f.begin() + (o0 + n) * 205);
    }
  }
  EXPECT_EQ(expect_offset, feats.shape[0]);
  // Stats: mean and unbiased std over the training frames (float32 storage of the features).
  const auto st = io::SafeTensors::load(out + "/stats.safetensors");
  const auto mean = st.get("mean").to_f64(), sd = st.get("std").to_f64();
  const size_t rows = train_rows.size() / 205;
  ASSERT_GT(rows, 2u);
  // 64: a foot rotation (identity in every frame, so std 1 by the builder's rule).
  for (int d : {0, 1, 3, 10, 64, 100, 150, 204}) {
    double m = 0, v = 0;
    for (size_t r = 0; r < rows; ++r) m += train_rows[r * 205 + d];
    m /= rows;
    for (size_t r = 0; r < rows; ++r)
      v += (train_rows[r * 205 + d] - m) * (train_rows[r * 205 + d] - m);
    v /= (rows - 1);
    EXPECT_NEAR(mean[d], m, 1e-5 * (1 + std::abs(m))) << d;
    const double expect_sd = std::sqrt(v) < 1e-6 ? 1.0 : std::sqrt(v);
    EXPECT_NEAR(sd[d], expect_sd, 1e-5 * (1 + expect_sd)) << d;
  }
  // The test list holds exactly the test source clips.
  const std::string tl = core::read_file(out + "/test_clips.txt");
  int n_test = 0;
  for (const auto& [src, split] : split_of_source)
    if (split == "test") {
      EXPECT_NE(tl.find(src + "\n"), std::string::npos) << src;
      ++n_test;
    }
  EXPECT_EQ(n_test, sum.split_clips.at("test"));
}

TEST(DatasetBuilder, SkipsBadClipsWithANote) {
  const auto rest = golden_rest();
  data::DatasetBuildOptions o;
  o.rest_joints = rest;
  auto clips = synthetic_clips(3);
  const auto sum = data::build_dataset(clips, o, [&](const std::string& p) {
    if (p.back() == '1') throw_format(p + ":3: broken BVH");
    return synthetic_bandai(p, rest);
  });
  EXPECT_EQ(sum.source_clips, 2);
  EXPECT_EQ(sum.skipped, 1);
  ASSERT_FALSE(sum.notes.empty());
  EXPECT_NE(sum.notes[0].find("broken BVH"), std::string::npos);
  EXPECT_THROW(
      data::build_dataset(
          clips, o, [](const std::string& p) -> data::SourceMotion { throw_format(p + ": nope"); }),
      Error);
}

TEST(DatasetBuilder, ScansASourceFolder) {
  const std::string dir = test::temp_dir("mocap_scan");
  EXPECT_THROW(data::scan_mocap_dir(dir), Error);  // nothing known in it
  std::filesystem::create_directories(dir + "/accad-male1/bvh");
  std::filesystem::create_directories(dir + "/reactidle/genuine");
  core::write_file_atomic(dir + "/accad-male1/bvh/Male1_B6_WalkBackwards.bvh", std::string("x"));
  core::write_file_atomic(dir + "/reactidle/genuine/000_genuine.bvh", std::string("x"));
  const auto scan = data::scan_mocap_dir(dir);
  ASSERT_EQ(scan.clips.size(), 2u);
  EXPECT_EQ(scan.clips[0].id, "accad/Male1_B6_WalkBackwards");
  EXPECT_EQ(scan.clips[0].table, "accad");
  EXPECT_EQ(scan.clips[1].id, "reactidle/genuine_000_genuine");
  EXPECT_GE(scan.notes.size(), 3u);  // bandai, cmu and cmu131 missing
}

// Forward walks also enter played backwards as "walk backwards" (with mirrors, in the source
// clip's split); other actions do not; the table is checked against the caption catalogue.
TEST(DatasetBuilder, TimeReversedCopiesOfForwardWalks) {
  const auto rest = golden_rest();
  const std::string out = test::temp_dir("dataset_reversed");
  std::vector<data::ClipSource> clips;
  for (int i = 0; i < 6; ++i) {
    const std::string stem = "dataset-1_walk_normal_" + std::to_string(200 + i);
    clips.push_back({"bandai/" + stem, "bandai", "/nowhere/" + stem + std::to_string(i), "bandai",
                     data::bandai_label(stem)});
  }
  const auto raise = synthetic_clips(2);
  clips.insert(clips.end(), raise.begin(), raise.end());
  data::DatasetBuildOptions o;
  o.out_dir = out;
  o.rest_joints = rest;
  o.captions_per_clip = 3;
  o.thin_action_clips = 0;
  o.reverse_actions = {{"walk", "walk_backwards"}};
  const auto load = [&](const std::string& p) { return synthetic_bandai(p, rest); };
  const auto sum = data::build_dataset(clips, o, load);
  EXPECT_EQ(sum.source_clips, 8);
  EXPECT_EQ(sum.reversed_clips, 6);
  EXPECT_EQ(sum.clips, 6 * 4 + 2 * 2);
  EXPECT_GT(sum.actions.at("walk").forward_speed, 0.5);
  const auto& rev = sum.actions.at("walk_backwards (reversed walk)");
  EXPECT_EQ(rev.clips, 6);
  EXPECT_NEAR(rev.forward_speed, -sum.actions.at("walk").forward_speed, 0.05);
  EXPECT_EQ(sum.actions.count("walk_backwards"), 0u);  // counted apart from captured ones

  const auto index = nlohmann::json::parse(core::read_file(out + "/index.json"));
  const auto f = io::SafeTensors::load(out + "/features.safetensors").get("features").to_f64();
  std::map<std::string, nlohmann::json> by_id;
  for (const auto& c : index["clips"]) by_id[c["id"]] = c;
  EXPECT_EQ(by_id.size(), 28u);
  for (int i = 0; i < 6; ++i) {
    const std::string id = "bandai/dataset-1_walk_normal_" + std::to_string(200 + i);
    ASSERT_TRUE(by_id.count(id + "#R") && by_id.count(id + "#R#M")) << id;
    const auto& fwd = by_id[id];
    for (const std::string v : {"#R", "#R#M"}) {
      const auto& c = by_id[id + v];
      EXPECT_TRUE(c["reversed"].get<bool>());
      EXPECT_EQ(c["mirrored"].get<bool>(), v == "#R#M");
      EXPECT_EQ(c["split"], fwd["split"]);
      EXPECT_EQ(c["source_clip"], id);
      EXPECT_EQ(c["actions"], nlohmann::json::array({"walk_backwards"}));
      for (const auto& cap : c["captions"]) {
        const std::string text = cap["text"];
        EXPECT_NE(text.find("back"), std::string::npos) << text;
        EXPECT_EQ(cap["parts"], nlohmann::json::array({"legs"})) << text;
      }
      // Frame t is the source's frame T-1-t: the root height agrees, the velocity flips.
      const int64_t n = c["n_frames"], a = fwd["offset"], b = c["offset"];
      ASSERT_EQ(n, fwd["n_frames"].get<int64_t>());
      if (v == "#R") {
        EXPECT_NEAR(f[b * 205], f[(a + n - 1) * 205], 1e-5);
        double sf = 0, sr = 0;
        for (int64_t t = 0; t + 1 < n; ++t) sf += f[(a + t) * 205 + 2], sr += f[(b + t) * 205 + 2];
        EXPECT_LT(sf, 0);
        EXPECT_NEAR(sr, -sf, 0.05 * std::abs(sf));
      }
    }
    EXPECT_FALSE(fwd["reversed"].get<bool>());
  }

  o.out_dir.clear();
  o.reverse_actions.clear();
  EXPECT_EQ(data::build_dataset(clips, o, load).clips, 8 * 2);
  o.reverse_actions = {{"walk", "moonwalk"}};
  try {
    data::build_dataset(clips, o, load);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--reverse: 'moonwalk'"), std::string::npos) << e.what();
  }
}

// --pad-short: clips shorter than S seconds whose ends are at rest are held there until they
// last S; clips moving at both ends are left as they are; 0 (the default) changes nothing.
TEST(DatasetBuilder, PadShortHoldsStillEndsOnly) {
  const auto rest = golden_rest();
  const std::string out = test::temp_dir("dataset_pad_short");
  const std::string out0 = test::temp_dir("dataset_pad_short_off");
  std::vector<data::ClipSource> clips;
  for (int i = 0; i < 3; ++i) {  // standing raises, 1.5-2.1 s, still at both ends
    const std::string stem = "dataset-2_raise-up-left-hand_happy_" + std::to_string(300 + i);
    clips.push_back({"bandai/" + stem, "bandai", "/nowhere/still" + std::to_string(i * 2), "bandai",
                     data::bandai_label(stem)});
  }
  const auto moving = synthetic_clips(2);  // walking raises, moving at both ends
  clips.insert(clips.end(), moving.begin(), moving.end());
  data::DatasetBuildOptions o;
  o.rest_joints = rest;
  o.captions_per_clip = 2;
  o.thin_action_clips = 0;
  const auto load = [&](const std::string& p) { return synthetic_bandai(p, rest); };
  o.out_dir = out0;
  const auto sum0 = data::build_dataset(clips, o, load);
  EXPECT_EQ(sum0.padded_clips, 0);
  o.out_dir = out;
  o.pad_short_seconds = 3.0;
  const auto sum = data::build_dataset(clips, o, load);
  EXPECT_EQ(sum.padded_clips, 3);
  EXPECT_EQ(sum.unpadded_short, 2);
  EXPECT_DOUBLE_EQ(sum.seconds, sum0.seconds);  // source seconds, not padded ones
  const auto i0 = nlohmann::json::parse(core::read_file(out0 + "/index.json"));
  const auto i1 = nlohmann::json::parse(core::read_file(out + "/index.json"));
  EXPECT_EQ(i1["summary"]["padded_clips"], 3);
  EXPECT_FALSE(i0["summary"].contains("padded_clips"));
  const auto f0 = io::SafeTensors::load(out0 + "/features.safetensors").get("features").to_f64();
  const auto f1 = io::SafeTensors::load(out + "/features.safetensors").get("features").to_f64();
  std::map<std::string, nlohmann::json> by_id;
  for (const auto& c : i0["clips"]) by_id[c["id"]] = c;
  ASSERT_EQ(i1["clips"].size(), by_id.size());
  for (const auto& c : i1["clips"]) {
    const std::string id = c["id"];
    const auto& u = by_id.at(id);
    const int64_t n0 = u["n_frames"], n1 = c["n_frames"], a = u["offset"], b = c["offset"];
    if (id.find("_30") == std::string::npos) {  // a walking raise: unchanged
      EXPECT_EQ(n1, n0) << id;
      continue;
    }
    ASSERT_EQ(n1, 61) << id;  // 3 s at 20 fps, both ends held: half the frames before
    const int64_t before = (61 - n0) / 2;
    // The held frames stand still: no root or joint velocity there.
    for (int64_t t = 0; t + 1 < before; ++t)
      for (int d = 1; d <= 3; ++d) EXPECT_NEAR(f1[(b + t) * 205 + d], 0.0, 1e-9) << id << " " << t;
    // The clip's own frames have the features they had unpadded (the last one's velocity aside).
    double worst = 0;
    for (int64_t t = 0; t + 1 < n0; ++t)
      for (int d = 0; d < 205; ++d)
        worst = std::max(worst, std::abs(f1[(b + before + t) * 205 + d] - f0[(a + t) * 205 + d]));
    EXPECT_LT(worst, 1e-6) << id;
  }
}
