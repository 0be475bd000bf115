#include "data/dataset_builder.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "core/file_util.h"
#include "data/clip_labels.h"
#include "io/safetensors.h"
#include "motion/mirroring.h"
#include "motion/rotation.h"
#include "motion/skeleton.h"
#include "motion/smplrifke.h"
#include "motion/time_reversal.h"
#include "stmc/error.h"
#include "text/tokenizer.h"

namespace stmc::data {
namespace {

namespace sr = motion::smplrifke;

constexpr double kMinStd = 1e-6;  // below this a feature is treated as constant

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string action_key(const ActionSpec& a) {
  switch (a.side) {
    case Side::kLeft:
      return a.action + " (left)";
    case Side::kRight:
      return a.action + " (right)";
    case Side::kBoth:
      return a.action + " (both)";
    default:
      return a.action;
  }
}

nlohmann::json parts_json(BodyPartSet parts) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < kNumBodyParts; ++i)
    if (parts & (1u << i)) j.push_back(std::string(kBodyPartNames[i]));
  return j;
}

// Per-dimension running mean / M2 (Welford), merged per clip for accuracy over ~1e6 frames.
struct RunningStats {
  int64_t n = 0;
  std::vector<double> mean = std::vector<double>(sr::kNumFeats, 0.0);
  std::vector<double> m2 = std::vector<double>(sr::kNumFeats, 0.0);
  void add(const std::vector<double>& feats, int t_count) {
    for (int t = 0; t < t_count; ++t) {
      ++n;
      const double* x = &feats[static_cast<size_t>(t) * sr::kNumFeats];
      for (int d = 0; d < sr::kNumFeats; ++d) {
        const double delta = x[d] - mean[d];
        mean[d] += delta / static_cast<double>(n);
        m2[d] += delta * (x[d] - mean[d]);
      }
    }
  }
};

// Decoded-motion checks of one clip (dataset_builder.h, SourceQuality).
struct DecodeCheck {
  double upright = 0, bone_std_mean = 0, bone_std_max = 0, max_error = 0;
};

DecodeCheck check_decoded(const Motion& m, const std::vector<double>& feats) {
  const motion::Vec3 aa0{m.poses[0], m.poses[1], m.poses[2]};
  const double heading0 = motion::matrix_to_euler_zyx(motion::axis_angle_to_matrix(aa0))[0];
  const auto dec = sr::decode(feats, heading0);
  DecodeCheck c;
  const int n = m.n_frames;
  int up = 0;
  for (int t = 0; t < n; ++t) {
    const double* q = &dec.joints[static_cast<size_t>(t) * kNumJoints * 3];
    if (q[15 * 3 + 2] > q[2]) ++up;
  }
  for (size_t i = 0; i < dec.joints.size(); ++i) {
    // The decoder starts the trajectory at XY = 0: compare after the same offset.
    const size_t c3 = i % 3;
    const double off = c3 < 2 ? m.trans[c3] : 0.0;
    c.max_error = std::max(c.max_error, std::abs(dec.joints[i] + off - m.joints[i]));
  }
  c.upright = static_cast<double>(up) / n;
  double sum_std = 0;
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = motion::kSmplParents[j];
    double s = 0, s2 = 0;
    for (int t = 0; t < n; ++t) {
      const double* q = &dec.joints[static_cast<size_t>(t) * kNumJoints * 3];
      const double l = std::sqrt((q[3 * j] - q[3 * p]) * (q[3 * j] - q[3 * p]) +
                                 (q[3 * j + 1] - q[3 * p + 1]) * (q[3 * j + 1] - q[3 * p + 1]) +
                                 (q[3 * j + 2] - q[3 * p + 2]) * (q[3 * j + 2] - q[3 * p + 2]));
      s += l;
      s2 += l * l;
    }
    const double mean = s / n;
    const double sd = std::sqrt(std::max(0.0, s2 / n - mean * mean));
    sum_std += sd;
    c.bone_std_max = std::max(c.bone_std_max, sd);
  }
  c.bone_std_mean = sum_std / (kNumJoints - 1);
  return c;
}

// Frame means of the label sanity measures of ActionCount.
void motion_sanity(const Motion& m, double* forward_speed, double* wrist_lr) {
  double fwd = 0, lr = 0;
  for (int t = 0; t < m.n_frames; ++t) {
    const double* q = &m.joints[static_cast<size_t>(t) * kNumJoints * 3];
    lr += q[3 * 20 + 2] - q[3 * 21 + 2];
    if (t + 1 < m.n_frames) {
      const double* n = q + kNumJoints * 3;
      // forward = left x up (the rest pose: left +X, forward -Y).
      double fx = q[3 * 1 + 1] - q[3 * 2 + 1], fy = -(q[3 * 1] - q[3 * 2]);
      const double len = std::sqrt(fx * fx + fy * fy);
      if (len > 0) fwd += ((n[0] - q[0]) * fx + (n[1] - q[1]) * fy) / len * m.fps;
    }
  }
  *forward_speed = m.n_frames > 1 ? fwd / (m.n_frames - 1) : 0;
  *wrist_lr = lr / m.n_frames;
}

// A safetensors file with one F32 tensor, streamed (the features are ~0.6 GB).
void write_features(const std::string& path, const std::vector<float>& feats, int64_t rows) {
  const uint64_t bytes = static_cast<uint64_t>(feats.size()) * sizeof(float);
  nlohmann::json h;
  h["features"] = {
      {"dtype", "F32"}, {"shape", {rows, sr::kNumFeats}}, {"data_offsets", {0, bytes}}};
  h["__metadata__"] = {{"format", "stmc-dataset-1"}, {"fps", "20"}};
  std::string header = h.dump();
  while (header.size() % 8) header += ' ';
  core::write_file_atomic(path, [&](std::ostream& os) {
    const uint64_t n = header.size();
    char len[8];
    for (int i = 0; i < 8; ++i) len[i] = static_cast<char>((n >> (8 * i)) & 0xff);
    os.write(len, 8);
    os.write(header.data(), static_cast<std::streamsize>(header.size()));
    os.write(reinterpret_cast<const char*>(feats.data()), static_cast<std::streamsize>(bytes));
  });
}

// The action a clip's time-reversed copy shows, or "" for no copy: only clips of one action
// that the table maps, and no source sentences (they describe the clip as captured).
std::string reversed_action(const ClipLabel& label,
                            const std::map<std::string, std::string>& table) {
  if (label.actions.size() != 1 || !label.free_texts.empty()) return "";
  const auto it = table.find(label.actions[0].action);
  return it == table.end() ? "" : it->second;
}

// A walk or run whose pelvis moves under 0.3 m/s horizontally (start to end).
bool in_place_locomotion(const ClipLabel& label, const Motion& m) {
  if (label.actions.size() != 1 || m.n_frames < 2) return false;
  static const std::set<std::string> kLocomotion = {"walk", "walk_slow",      "walk_fast",    "run",
                                                    "dash", "walk_backwards", "run_backwards"};
  if (!kLocomotion.count(label.actions[0].action)) return false;
  const size_t last = static_cast<size_t>(m.n_frames - 1) * 3;
  const double d = std::hypot(m.trans[last] - m.trans[0], m.trans[last + 1] - m.trans[1]);
  return d / ((m.n_frames - 1) / m.fps) < 0.3;
}

}  // namespace

std::string split_of(const std::string& id, double val_fraction, double test_fraction) {
  const double u = static_cast<double>(fnv1a(id) % 1000000) / 1e6;
  if (u < test_fraction) return "test";
  if (u < test_fraction + val_fraction) return "val";
  return "train";
}

DatasetSummary build_dataset(const std::vector<ClipSource>& clips, const DatasetBuildOptions& opts,
                             const SourceLoader& load, const ProgressFn& progress) {
  return build_dataset(clips, opts, ClipLoader([&](const ClipSource& c) { return load(c.path); }),
                       progress);
}

DatasetSummary build_dataset(const std::vector<ClipSource>& clips, const DatasetBuildOptions& opts,
                             const ClipLoader& load, const ProgressFn& progress) {
  if (opts.rest_joints.size() != kNumJoints * 3)
    throw_invalid("build_dataset: rest_joints must be [24, 3]");
  if (opts.captions_per_clip < 1) throw_invalid("--captions must be at least 1");
  for (const auto& [from, to] : opts.reverse_actions)
    for (const auto& k : {from, to})
      if (!is_caption_action(k))
        throw_invalid("--reverse: '" + k + "' is not an action of the caption catalogue (" + from +
                      "=" + to + ")");
  const bool write = !opts.out_dir.empty();
  if (write) std::filesystem::create_directories(opts.out_dir);

  // Thin actions (few source clips) stay in train.
  std::map<std::string, int> clips_per_action;
  for (const auto& c : clips)
    for (const auto& a : c.label.actions) ++clips_per_action[a.action];

  DatasetSummary sum;
  RetargetOptions ropts;
  ropts.rest_joints = opts.rest_joints;
  ropts.out_fps = 20.0;
  RunningStats stats;
  std::vector<float> features;
  nlohmann::json index_clips = nlohmann::json::array();
  std::vector<std::string> test_ids, all_captions;
  int64_t offset = 0;
  int done = 0;
  for (const auto& clip : clips) {
    if (progress) progress(done, static_cast<int>(clips.size()), clip.id);
    ++done;
    Motion m;
    RetargetReport rep;
    try {
      const SourceMotion src = load(clip);
      const RetargetTable& table = retarget_table(clip.table);
      if (!src.rest_positions.empty()) {
        // Where the file came from, without the clip: one rest pose per file.
        const std::string file =
            clip.format == "scene" ? clip.id.substr(0, clip.id.rfind('/')) : clip.id;
        if (!sum.rest_poses.count(file)) {
          const RestPoseCheck rc = check_rest_pose(src, table);
          char buf[160];
          std::snprintf(buf, sizeof(buf), "%s (arms %.0f deg below the horizontal)",
                        rc.kind.c_str(), rc.arm_angle_deg);
          sum.rest_poses[file] = buf;
        }
      }
      m = retarget(src, table, ropts, &rep);
    } catch (const Error& e) {
      sum.notes.push_back(clip.id + ": " + e.what() + " (skipped)");
      ++sum.skipped;
      continue;
    }
    const double seconds = (m.n_frames - 1) / 20.0;
    const double min_seconds = clip.stylized ? opts.stylized_min_seconds : opts.min_seconds;
    if (seconds < min_seconds - 1e-9 || m.n_frames < sr::kMinEncodeFrames + 1) {
      sum.notes.push_back(clip.id + ": " + std::to_string(seconds) + " s, shorter than " +
                          (clip.stylized ? "the stylized minimum" : "--min-seconds") +
                          " (skipped)");
      ++sum.skipped;
      continue;
    }
    if (clip.stylized && in_place_locomotion(clip.label, m)) {
      // Game walk and run cycles animate in place (the feet slide back under a still pelvis):
      // as walk or run examples they would teach gliding; the captured data has hundreds.
      sum.notes.push_back(clip.id + ": an in-place " + clip.label.actions[0].action +
                          " cycle (pelvis under 0.3 m/s; skipped)");
      ++sum.skipped;
      continue;
    }
    ClipLabel label = clip.label;
    resolve_unknown_sides(&label, m);
    if (opts.on_clip) opts.on_clip(clip, label, m);
    const int pad_frames =
        static_cast<int>(std::lround(opts.pad_short_seconds * m.fps)) + 1 - m.n_frames;
    if (opts.pad_short_seconds > 0 && pad_frames > 0) {
      const bool rest0 = motion::mean_joint_speed(m, 0, 1) < opts.pad_rest_speed;
      const bool rest1 =
          motion::mean_joint_speed(m, m.n_frames - 2, m.n_frames - 1) < opts.pad_rest_speed;
      if (rest0 || rest1) {
        const int before = rest0 && rest1 ? pad_frames / 2 : rest0 ? pad_frames : 0;
        m = motion::hold_ends(m, before, pad_frames - before);
        ++sum.padded_clips;
      } else {
        ++sum.unpadded_short;
      }
    }
    bool thin = false;
    for (const auto& a : label.actions)
      thin = thin || clips_per_action[a.action] < opts.thin_action_clips;
    const std::string split =
        thin ? "train" : split_of(clip.id, opts.val_fraction, opts.test_fraction);
    std::vector<Caption> captions;
    try {
      captions = make_captions(label, opts.seed ^ fnv1a(clip.id), opts.captions_per_clip);
    } catch (const Error& e) {
      sum.notes.push_back(clip.id + ": " + e.what() + " (skipped)");
      ++sum.skipped;
      continue;
    }

    // Quality (per source).
    const auto feats = sr::encode(m);
    auto& q = sum.quality[clip.source];
    const DecodeCheck dc = check_decoded(m, feats);
    q.frames += m.n_frames;
    q.upright_fraction += dc.upright * m.n_frames;
    q.bone_std_mean += dc.bone_std_mean * m.n_frames;
    q.bone_std_max = std::max(q.bone_std_max, dc.bone_std_max);
    q.decode_error_max = std::max(q.decode_error_max, dc.max_error);
    q.foot_skate += rep.foot_skate * m.n_frames;
    q.source_foot_skate += rep.source_foot_skate * m.n_frames;
    for (int j = 0; j < kNumJoints; ++j)
      if (std::isfinite(rep.joint_error[j])) {
        q.joint_error[j] += rep.joint_error[j];
        ++q.joint_error_clips[j];
      }
    for (int j = 0; j < kNumJoints; ++j)
      if (std::isfinite(rep.bone_angle_deg[j])) {
        q.bone_angle_deg[j] += rep.bone_angle_deg[j];
        ++q.bone_angle_clips[j];
      }
    ++q.clips;

    ++sum.source_clips;
    if (clip.stylized) ++sum.stylized_clips;
    ++sum.split_clips[split];
    sum.seconds += seconds;
    double fwd = 0, lr = 0, turn = 0;
    motion_sanity(m, &fwd, &lr);
    for (int t = 0; t + 1 < m.n_frames; ++t)
      turn += feats[static_cast<size_t>(t) * sr::kNumFeats + sr::kVelHeading];
    turn *= 180.0 / M_PI;
    const auto count = [&](const std::string& key, int n_captions, double fwd_speed,
                           double wrist_lr, double turn_deg) {
      auto& ac = sum.actions[key];
      ++ac.clips;
      ac.seconds += seconds;
      ac.captions += n_captions;
      ac.forward_speed += fwd_speed * seconds;  // seconds-weighted, divided at the end
      ac.wrist_left_minus_right += wrist_lr * seconds;
      ac.turn_degrees += turn_deg;  // per clip, divided by the clip count at the end
    };
    std::vector<std::string> keys;
    for (const auto& a : label.actions) keys.push_back(action_key(a));
    for (const auto& k : keys) count(k, static_cast<int>(captions.size()), fwd, lr, turn);
    if (split == "test") test_ids.push_back(clip.id);

    // The clip as captured, then (for a forward walk) played backwards as a backward walk;
    // each with its mirror.
    struct Variant {
      const Motion* motion;
      const std::vector<double>* feats;
      std::vector<Caption> captions;
      std::string suffix;
      std::vector<std::string> actions;
    };
    std::vector<Variant> variants;
    variants.push_back({&m, &feats, captions, "", keys});
    Motion reversed;
    std::vector<double> reversed_feats;
    const auto rev = reversed_action(label, opts.reverse_actions);
    if (!rev.empty()) {
      ClipLabel rl = label;
      rl.actions[0].action = rev;
      reversed = motion::reverse_motion(m);
      reversed_feats = sr::encode(reversed);
      auto rcaps = make_captions(rl, opts.seed ^ fnv1a(clip.id + "#R"), opts.captions_per_clip);
      double rfwd = 0, rlr = 0;
      motion_sanity(reversed, &rfwd, &rlr);
      // Counted apart from the captured clips of that action; the heading change flips.
      count(action_key(rl.actions[0]) + " (reversed " + keys[0] + ")",
            static_cast<int>(rcaps.size()), rfwd, rlr, -turn);
      variants.push_back(
          {&reversed, &reversed_feats, std::move(rcaps), "#R", {action_key(rl.actions[0])}});
      ++sum.reversed_clips;
    }

    for (const auto& v : variants) {
      for (int mirrored = 0; mirrored <= (opts.mirror ? 1 : 0); ++mirrored) {
        std::vector<double> f = mirrored ? sr::encode(motion::mirror_motion(*v.motion)) : *v.feats;
        std::vector<Caption> caps = v.captions;
        if (mirrored)
          for (auto& c : caps) c = mirror_caption(c);
        if (split == "train") stats.add(f, v.motion->n_frames);
        if (write) features.insert(features.end(), f.begin(), f.end());
        nlohmann::json jc;
        jc["id"] = clip.id + v.suffix + (mirrored ? "#M" : "");
        jc["source_clip"] = clip.id;
        jc["source"] = clip.source;
        jc["split"] = split;
        jc["mirrored"] = mirrored == 1;
        jc["reversed"] = !v.suffix.empty();
        jc["offset"] = offset;
        jc["n_frames"] = v.motion->n_frames;
        jc["multi_action"] = v.actions.size() > 1;
        jc["actions"] = v.actions;
        jc["style"] = label.style;
        if (clip.stylized) {  // only here, so indexes without such clips are as before
          jc["stylized"] = true;
          jc["weight"] = opts.stylized_weight;
        }
        nlohmann::json jcap = nlohmann::json::array();
        for (const auto& c : caps) {
          jcap.push_back({{"text", c.text}, {"parts", parts_json(c.parts)}});
          all_captions.push_back(c.text);
        }
        jc["captions"] = jcap;
        index_clips.push_back(jc);
        offset += v.motion->n_frames;
        sum.captions += static_cast<int>(caps.size());
        ++sum.clips;
      }
    }
  }
  if (progress) progress(done, static_cast<int>(clips.size()), "");
  sum.frames = offset;
  for (auto& [k, a] : sum.actions)
    if (a.seconds > 0) {
      a.forward_speed /= a.seconds;
      a.wrist_left_minus_right /= a.seconds;
      a.turn_degrees /= a.clips;
    }
  for (auto& [name, q] : sum.quality) {
    if (q.frames > 0) {
      q.upright_fraction /= q.frames;
      q.foot_skate /= q.frames;
      q.source_foot_skate /= q.frames;
      q.bone_std_mean /= q.frames;
    }
    for (int j = 0; j < kNumJoints; ++j)
      q.joint_error[j] = q.joint_error_clips[j] ? q.joint_error[j] / q.joint_error_clips[j] : NAN;
    for (int j = 0; j < kNumJoints; ++j)
      q.bone_angle_deg[j] =
          q.bone_angle_clips[j] ? q.bone_angle_deg[j] / q.bone_angle_clips[j] : NAN;
  }
  if (sum.source_clips == 0)
    throw_invalid("no clip could be converted: " +
                  (sum.notes.empty() ? std::string("no input") : sum.notes[0]));
  if (!write) return sum;
  if (stats.n < 2) throw_invalid("fewer than 2 training frames: cannot compute statistics");

  write_features(opts.out_dir + "/features.safetensors", features, offset);
  {
    std::vector<double> sd(sr::kNumFeats);
    // A feature that never varies in our data (the foot rotations 10/11, which the retargeter
    // leaves at identity) gets std 1 instead of 0: (x - mean) / (0 + 1e-12) would turn float
    // noise into huge values. Such features normalise to 0 either way.
    for (int d = 0; d < sr::kNumFeats; ++d) {
      sd[d] = std::sqrt(stats.m2[d] / static_cast<double>(stats.n - 1));
      if (sd[d] < kMinStd) sd[d] = 1.0;
    }
    io::SafeTensors st;
    st.add("mean", io::TensorData::from_f64({sr::kNumFeats}, stats.mean));
    st.add("std", io::TensorData::from_f64({sr::kNumFeats}, sd));
    core::write_file_atomic(opts.out_dir + "/stats.safetensors", st.serialize());
  }
  {
    std::string t;
    for (const auto& id : test_ids) t += id + "\n";
    core::write_file_atomic(opts.out_dir + "/test_clips.txt", t);
  }
  if (!opts.glove_path.empty()) {
    const auto glove = text::WordVectors::load(opts.glove_path);
    // The templates of the mocap-extra actions only when the data has them: a build of the
    // earlier sources keeps the vocabulary it had.
    std::vector<std::string> texts = render_all_templates(/*with_extra_actions=*/false);
    for (const auto& [action, n] : clips_per_action)
      if (is_extra_action(action)) {
        const auto t = render_action_templates(action);
        texts.insert(texts.end(), t.begin(), t.end());
      }
    texts.insert(texts.end(), all_captions.begin(), all_captions.end());
    texts.insert(texts.end(), opts.vocab_texts.begin(), opts.vocab_texts.end());
    // The motion words at the end of our GloVe file (after its 40,000 most frequent words).
    std::vector<std::string> motion_words;
    for (int i = 40000; i < glove.size(); ++i) motion_words.push_back(glove.words()[i]);
    const auto vocab = text::build_vocabulary(glove, texts, opts.vocab_top_words, motion_words,
                                              &sum.vocab_missing);
    io::SafeTensors st;
    vocab.add_to(&st, "text");
    core::write_file_atomic(opts.out_dir + "/vocab.safetensors", st.serialize());
    sum.vocab_words = vocab.size();
  }
  nlohmann::json index;
  index["format"] = "stmc-dataset-1";
  index["fps"] = 20;
  index["n_feats"] = sr::kNumFeats;
  index["n_frames"] = offset;
  index["features"] = "features.safetensors";
  index["stats"] = "stats.safetensors";
  index["clips"] = index_clips;
  nlohmann::json js;
  js["source_clips"] = sum.source_clips;
  js["reversed_clips"] = sum.reversed_clips;
  js["clips"] = sum.clips;
  js["hours"] = sum.seconds / 3600.0;
  js["captions"] = sum.captions;
  js["splits"] = sum.split_clips;
  for (const auto& [k, a] : sum.actions)
    js["actions"][k] = {{"clips", a.clips},
                        {"hours", a.seconds / 3600.0},
                        {"captions", a.captions},
                        {"forward_speed", a.forward_speed},
                        {"wrist_left_minus_right", a.wrist_left_minus_right},
                        {"turn_degrees", a.turn_degrees}};
  js["notes"] = sum.notes;
  if (sum.stylized_clips) js["stylized_clips"] = sum.stylized_clips;
  if (opts.pad_short_seconds > 0) {
    js["pad_short_seconds"] = opts.pad_short_seconds;
    js["padded_clips"] = sum.padded_clips;
    js["unpadded_short_clips"] = sum.unpadded_short;
  }
  if (!sum.rest_poses.empty()) js["rest_poses"] = sum.rest_poses;
  index["summary"] = js;
  core::write_file_atomic(opts.out_dir + "/index.json", index.dump(1));
  return sum;
}

std::string format_summary(const DatasetSummary& s) {
  std::string out;
  char buf[512];
  std::snprintf(
      buf, sizeof(buf),
      "%d source clips (%d also time-reversed; %d with mirrors and reversals), %.2f h, %d "
      "captions, %lld frames\n",
      s.source_clips, s.reversed_clips, s.clips, s.seconds / 3600.0, s.captions,
      static_cast<long long>(s.frames));
  out += buf;
  for (const auto& [k, n] : s.split_clips) {
    std::snprintf(buf, sizeof(buf), "  %-6s %5d source clips\n", k.c_str(), n);
    out += buf;
  }
  out +=
      "\naction                         clips    hours  captions  fwd m/s  wristL-R m  turn deg\n";
  for (const auto& [k, a] : s.actions) {
    std::snprintf(buf, sizeof(buf), "%-28s %7d %8.3f %9d %8.2f %10.3f %9.0f\n", k.c_str(), a.clips,
                  a.seconds / 3600.0, a.captions, a.forward_speed, a.wrist_left_minus_right,
                  a.turn_degrees);
    out += buf;
  }
  out += "\nretarget quality per source (decoded training motions)\n";
  out +=
      "source      clips  upright  bone-std mean/max (mm)  decode err (mm)  foot skate m/s "
      "(ours / source)\n";
  for (const auto& [k, q] : s.quality) {
    std::snprintf(buf, sizeof(buf), "%-10s %6d  %6.1f%%  %8.3f / %8.3f  %12.4f  %8.3f / %.3f\n",
                  k.c_str(), q.clips, 100 * q.upright_fraction, 1000 * q.bone_std_mean,
                  1000 * q.bone_std_max, 1000 * q.decode_error_max, q.foot_skate,
                  q.source_foot_skate);
    out += buf;
  }
  out +=
      "\nper joint, after retargeting vs the mapped source joints (source scaled to the SMPL "
      "leg length): position error (mm) | angle of the bone from its parent (deg)\n";
  out += "joint          ";
  for (const auto& [k, q] : s.quality) {
    std::snprintf(buf, sizeof(buf), "%18s", k.c_str());
    out += buf;
  }
  out += "\n";
  for (int j = 0; j < kNumJoints; ++j) {
    std::snprintf(buf, sizeof(buf), "%-15s", std::string(motion::kSmplJointNames[j]).c_str());
    out += buf;
    for (const auto& [k, q] : s.quality) {
      char e[24] = "-", a[24] = "-";
      if (std::isfinite(q.joint_error[j]))
        std::snprintf(e, sizeof(e), "%.1f", 1000 * q.joint_error[j]);
      if (std::isfinite(q.bone_angle_deg[j]))
        std::snprintf(a, sizeof(a), "%.1f", q.bone_angle_deg[j]);
      std::snprintf(buf, sizeof(buf), "%10s |%6s", e, a);
      out += buf;
    }
    out += "\n";
  }
  if (s.stylized_clips) {
    std::snprintf(buf, sizeof(buf), "\nstylized (artist-keyframed) source clips: %d\n",
                  s.stylized_clips);
    out += buf;
  }
  if (s.padded_clips || s.unpadded_short) {
    std::snprintf(buf, sizeof(buf),
                  "short source clips held at a still end (--pad-short): %d; moving at both "
                  "ends, left as they are: %d\n",
                  s.padded_clips, s.unpadded_short);
    out += buf;
  }
  if (!s.rest_poses.empty()) {
    out += "\nrest pose of each non-BVH source file (detected from its rest skeleton)\n";
    for (const auto& [file, pose] : s.rest_poses) out += "  " + file + ": " + pose + "\n";
  }
  if (s.vocab_words) {
    std::snprintf(buf, sizeof(buf), "\nvocabulary: %d words; not in GloVe:", s.vocab_words);
    out += buf;
    for (const auto& w : s.vocab_missing) out += " " + w;
    out += "\n";
  }
  return out;
}

}  // namespace stmc::data
