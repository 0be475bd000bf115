// `stmc data build`: mocap clips -> a training set (docs/data.md, "Dataset format").
//
// Per source clip: load (SourceLoader, e.g. the BVH reader + FK), retarget to SMPL at 20 fps,
// resolve unknown gesture sides from the motion, caption, encode the 205-d features (double,
// stored as float32), and the same for its mirror (left/right swapped in motion, captions and
// body parts). The split is by source clip (a hash of its id), so a clip and its mirror share a
// split and test clips are never trained on; actions with fewer than `thin_action_clips` clips
// keep all their clips in train. Normalizer statistics are the mean and unbiased std over all
// training frames (mirrors included), as the reference's save_stats (spec §4).
//
// Output folder:
//   features.safetensors  "features" F32 [N_frames, 205] (unnormalized; clips back to back)
//   stats.safetensors     "mean", "std" F64 [205] (train frames; a constant feature gets std 1)
//   index.json            per clip: id, source, split, mirrored, offset, n_frames, captions with
//                         body parts, actions, style, multi_action (stylized clips also
//                         "stylized": true and "weight"); plus the summary
//   test_clips.txt        the test clip ids (source clips, one per line), for evaluation
//   vocab.safetensors     GloVe subset ("text.words", "text.vectors"), when a GloVe file is given
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "data/mocap_sources.h"
#include "data/retarget.h"

namespace stmc::data {

struct DatasetBuildOptions {
  std::string out_dir;              // "" = do not write (a dry run, e.g. `stmc data check`)
  std::vector<double> rest_joints;  // our SMPL rest skeleton [24, 3]
  int captions_per_clip = 6;
  bool mirror = true;
  // Time-reversed copies (docs/data.md, `--reverse`): a clip whose one action is a key here also
  // enters the set played backwards, captioned as the mapped action, with its mirror, in the
  // source clip's split. E.g. {"walk", "walk_backwards"}: forward walks played backwards are
  // backward walks with real stepping (the captured ones are 20 clips). Off by default: the
  // shipped model was trained without them; a fine-tune with them walks backwards but loses
  // turns and text match (models/MODEL_CARD.md, "Time-reversed walks").
  std::map<std::string, std::string> reverse_actions;
  double val_fraction = 0.05;
  double test_fraction = 0.05;
  int thin_action_clips = 10;
  double min_seconds = 1.0;  // shorter clips are skipped
  // Artist-keyframed clips (ClipSource::stylized: Quaternius, KayKit) are short one-shots
  // (a punch 0.9 s, stand up 0.8 s): they are kept down to this length instead.
  double stylized_min_seconds = 0.6;
  // The sampling weight the trainer should give a stylized clip relative to a captured one
  // (index.json "weight" on stylized clips only; `--stylized-weight`). Default 0.5: the artist
  // clips teach actions the captured data lacks without pulling natural motion towards their
  // stylized timing.
  double stylized_weight = 0.5;
  // Short clips padded with stillness (`--pad-short S`; 0 = off, the default, so earlier
  // datasets build as they did). A clip shorter than S seconds has its first and last frames
  // held until it lasts S, half the frames at each end, but only at an end where the body is at
  // rest (mean joint speed under `pad_rest_speed` between the two edge frames); if one end is
  // at rest it gets them all, if neither the clip stays as it is. Mirrors and reversed copies
  // are made from the padded clip. Why: the artists' one-shots (a jump 0.75-1.2 s, a punch
  // 0.9 s) are shorter than the 2-10 s training crops and than the 3-6 s a prompt asks for, so
  // the model only ever sees them as whole, 1-s sequences (docs/data.md, "Short clips").
  double pad_short_seconds = 0;
  double pad_rest_speed = 0.5;  // m/s
  // Stylized walk and run clips whose pelvis moves under 0.3 m/s are skipped: game cycles
  // animate in place, and would teach walking as gliding (always on; docs/data.md).
  uint64_t seed = 1;                     // captions
  std::string glove_path;                // optional: write vocab.safetensors
  int vocab_top_words = 20000;           // most frequent GloVe words kept in the vocabulary
  std::vector<std::string> vocab_texts;  // more texts whose words the vocabulary must hold
  // Called with each converted source clip (20 fps, its label's sides resolved), before its
  // mirror; e.g. `stmc data check --probes` judges the new-action probes on the source clips.
  std::function<void(const ClipSource&, const ClipLabel&, const Motion&)> on_clip;
};

using SourceLoader = std::function<SourceMotion(const std::string& path)>;
// A loader that sees the whole clip (the scene formats need the animation index).
using ClipLoader = std::function<SourceMotion(const ClipSource& clip)>;
// done, total, current clip id.
using ProgressFn = std::function<void(int, int, const std::string&)>;

// Quality of the retargeted, encoded and decoded training motions of one source.
struct SourceQuality {
  int clips = 0;
  double frames = 0;
  std::array<double, kNumJoints> joint_error{};  // mean over clips of the retarget report (m)
  std::array<int, kNumJoints> joint_error_clips{};
  std::array<double, kNumJoints> bone_angle_deg{};  // mean over clips of the report's angles
  std::array<int, kNumJoints> bone_angle_clips{};
  double upright_fraction = 0;  // decoded frames with the head above the pelvis
  double bone_std_mean = 0;     // mean over bones of the std over frames of its length (m)
  double bone_std_max = 0;
  double decode_error_max = 0;  // max |decoded joints - retargeted joints| (m), after aligning
  double foot_skate = 0;        // frame-weighted means of the retarget report's (m/s)
  double source_foot_skate = 0;
};

struct ActionCount {
  int clips = 0;
  double seconds = 0;
  int captions = 0;
  // Label sanity (source clips, frame-weighted means): pelvis speed along the body's facing
  // direction (m/s; < 0 walking backwards) and left minus right wrist height (m; > 0 when the
  // left hand is raised).
  double forward_speed = 0;
  double wrist_left_minus_right = 0;
  double turn_degrees = 0;  // mean heading change per clip (> 0: to the left, counterclockwise)
};

struct DatasetSummary {
  int source_clips = 0;
  int clips = 0;           // with mirrors and reversed copies
  int reversed_clips = 0;  // source clips that also entered time-reversed
  int skipped = 0;
  std::map<std::string, int> split_clips;  // train / val / test source clips
  double seconds = 0;                      // source clips, at 20 fps
  int64_t frames = 0;                      // stored frames (mirrors, reversed copies included)
  int captions = 0;
  std::map<std::string, ActionCount> actions;  // source clips per action (a clip counts under
                                               // each of its actions); reversed copies under
                                               // "walk_backwards (reversed walk)"
  std::map<std::string, SourceQuality> quality;
  std::vector<std::string> notes;
  // The rest pose detected per source file of the non-BVH sources (check_rest_pose):
  // "quaternius/Male_Casual" -> "A-pose (arms 41 deg below the horizontal)".
  std::map<std::string, std::string> rest_poses;
  int stylized_clips = 0;  // source clips keyframed by artists
  int padded_clips = 0;    // source clips held at an end by `pad_short_seconds`
  int unpadded_short = 0;  // shorter than it, but moving at both ends (left as they are)
  std::vector<std::string> vocab_missing;
  int vocab_words = 0;
};

DatasetSummary build_dataset(const std::vector<ClipSource>& clips, const DatasetBuildOptions& opts,
                             const SourceLoader& load, const ProgressFn& progress = nullptr);
DatasetSummary build_dataset(const std::vector<ClipSource>& clips, const DatasetBuildOptions& opts,
                             const ClipLoader& load, const ProgressFn& progress = nullptr);

// The split of a source clip id: "train", "val" or "test" (FNV-1a hash of the id).
std::string split_of(const std::string& id, double val_fraction, double test_fraction);

// Human-readable tables of a summary (actions, splits, quality per source and joint).
std::string format_summary(const DatasetSummary& s);

}  // namespace stmc::data
