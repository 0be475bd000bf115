// Which frames and which text each training example uses (spec §4 "CFG dropout / data
// augmentation", docs/training.md). Per example:
//   - with P = drop_cond the text is empty (the unconditional input); of those, with
//     P = drop_trans the motion is a random crop of trans_min_s..trans_max_s of the whole clip
//     (the reference's drop_trans: it trains the transition crops STMC denoises unconditionally);
//   - otherwise a random crop of crop_min_s..crop_max_s (our replacement for the reference's
//     drop_motion_perc trimming, whose empty-motion bug we do not replicate); a clip shorter
//     than the minimum is taken whole, a multi-action clip is taken whole up to the maximum.
//   - the caption is drawn uniformly among the clip's captions (conditioned examples).
// Lengths are uniform in frames over [min, min(max, clip)], the start uniform over the clip.
// Clips are visited in a shuffled order per epoch (ClipOrder), so the loader position is just
// (epoch, position) and is restored exactly on resume. Torch-free.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "train/train_config.h"
#include "train/training_set.h"

namespace stmc::train {

using Rng = std::mt19937_64;

struct CropSpec {
  int clip = 0;             // index into the clip list
  int start = 0;            // first frame within the clip
  int length = 0;           // frames
  int caption = -1;         // caption index, -1 = empty text
  bool transition = false;  // an unconditional transition crop (drop_trans)
  // Body-part composition (data.mix_parts): the body parts outside `keep_parts` come from
  // frames [donor_start, donor_start + length) of clip `donor_clip` (-1: none).
  int donor_clip = -1;
  int donor_start = 0;
  BodyPartSet keep_parts = kAllBodyParts;
};

class CropSampler {
 public:
  CropSampler(const TrainConfig& config) : config_(config) {}
  // The donor pool of data.mix_donor_actions among `clips` (the list sample() is then called
  // with); throws Error(kInvalidInput) when the actions are set and no clip has one of them.
  void prepare_donors(const std::vector<TrainClip>& clips);
  // A training example from clip `clip_index` of `clips` (drop_cond / drop_trans applied).
  CropSpec sample(Rng& rng, const std::vector<TrainClip>& clips, int clip_index) const;
  // A conditioned crop with caption 0 (validation, as the reference's val uses index 0).
  CropSpec sample_conditioned(Rng& rng, const std::vector<TrainClip>& clips, int clip_index,
                              bool random_caption) const;

 private:
  TrainConfig config_;
  std::vector<int> donor_pool_;  // clip indices with a data.mix_donor_actions action
};

// True when one of the actions of `action_key` (index.json's actions joined with '+', each
// "name" or "name (side)") is named in `actions`.
bool action_key_has(const std::string& action_key, const std::vector<std::string>& actions);

// A shuffled pass over n clips per epoch; the permutation of an epoch depends only on
// (seed, epoch), so (epoch, pos) is the whole loader state.
class ClipOrder {
 public:
  ClipOrder(int n_clips, uint64_t seed) : n_(n_clips), seed_(seed) { reshuffle(); }
  int next();
  int64_t epoch() const { return epoch_; }
  int64_t position() const { return pos_; }
  void restore(int64_t epoch, int64_t pos);

 private:
  void reshuffle();
  int n_;
  uint64_t seed_;
  int64_t epoch_ = 0, pos_ = 0;
  std::vector<int> perm_;
};

// The epoch's visit list: clip indices into `clips`, each clip once, except that with
// min_clips > 0 the clips of an action key held by n < min_clips clips appear
// min(max_repeat, ceil(min_clips / n)) times (clips without an action key once); a clip with
// weight w < 1 (TrainClip::weight: an artist's clip) max(1, round(w · that)) times. In clip
// order, so a ClipOrder over its size shuffles the repeats among the rest.
inline constexpr int kMaxActionRepeat = 8;  // the default max_repeat (data.balance_max_repeat)
std::vector<int> epoch_slots(const std::vector<TrainClip>& clips, int min_clips,
                             int max_repeat = kMaxActionRepeat);

// The mt19937_64 state as text (the standard stream form) and back; errors name `label`.
std::string rng_state(const Rng& rng);
void set_rng_state(Rng& rng, const std::string& state, const std::string& label);

}  // namespace stmc::train
