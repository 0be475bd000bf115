#include "train/crop_sampler.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>

#include "stmc/error.h"

namespace stmc::train {

namespace {

int uniform_int(Rng& rng, int lo, int hi) {  // inclusive
  return std::uniform_int_distribution<int>(lo, hi)(rng);
}

bool bernoulli(Rng& rng, double p) {
  // Drawn even when p is 0 or 1, so the stream does not depend on the probabilities.
  return std::uniform_real_distribution<double>(0.0, 1.0)(rng) < p;
}

// A crop of [lo, hi] frames (clamped to the clip) at a uniform start.
void crop(Rng& rng, int n, int lo, int hi, CropSpec& c) {
  hi = std::min(hi, n);
  lo = std::min(lo, hi);
  c.length = uniform_int(rng, lo, hi);
  c.start = uniform_int(rng, 0, n - c.length);
}

}  // namespace

CropSpec CropSampler::sample_conditioned(Rng& rng, const std::vector<TrainClip>& clips,
                                         int clip_index, bool random_caption) const {
  const TrainClip& clip = clips.at(static_cast<size_t>(clip_index));
  CropSpec c;
  c.clip = clip_index;
  const int max_len = config_.frames(config_.crop_max_s);
  if (clip.multi_action && config_.whole_multi_action)
    crop(rng, clip.n_frames, max_len, max_len, c);  // whole, or the longest crop
  else
    crop(rng, clip.n_frames, config_.frames(config_.crop_min_s), max_len, c);
  const int n_caps = static_cast<int>(clip.captions.size());
  c.caption = random_caption ? uniform_int(rng, 0, n_caps - 1) : 0;
  return c;
}

CropSpec CropSampler::sample(Rng& rng, const std::vector<TrainClip>& clips, int clip_index) const {
  const bool empty = bernoulli(rng, config_.drop_cond);
  const bool trans = bernoulli(rng, config_.drop_trans);
  if (empty && trans) {
    const TrainClip& clip = clips.at(static_cast<size_t>(clip_index));
    CropSpec c;
    c.clip = clip_index;
    c.transition = true;
    crop(rng, clip.n_frames, config_.frames(config_.trans_min_s),
         config_.frames(config_.trans_max_s), c);
    return c;
  }
  CropSpec c = sample_conditioned(rng, clips, clip_index, /*random_caption=*/true);
  if (empty) {
    c.caption = -1;
    return c;
  }
  // Drawn only when enabled, so runs without it keep their random stream (exact resume).
  if (config_.mix_parts > 0) {
    const BodyPartSet parts =
        clips[static_cast<size_t>(clip_index)].captions[static_cast<size_t>(c.caption)].parts;
    if (bernoulli(rng, config_.mix_parts) && parts != kAllBodyParts) {
      // The focus draw only when enabled, so earlier configs keep their random stream.
      const bool focus = config_.mix_donor_share > 0 && bernoulli(rng, config_.mix_donor_share);
      const int donor = focus && !donor_pool_.empty()
                            ? donor_pool_[static_cast<size_t>(
                                  uniform_int(rng, 0, static_cast<int>(donor_pool_.size()) - 1))]
                            : uniform_int(rng, 0, static_cast<int>(clips.size()) - 1);
      const int n = clips[static_cast<size_t>(donor)].n_frames;
      if (donor != clip_index && n >= c.length) {
        c.donor_clip = donor;
        c.donor_start = uniform_int(rng, 0, n - c.length);
        c.keep_parts = parts;
      }
    }
  }
  return c;
}

bool action_key_has(const std::string& action_key, const std::vector<std::string>& actions) {
  size_t pos = 0;
  while (pos <= action_key.size()) {
    size_t end = action_key.find('+', pos);
    if (end == std::string::npos) end = action_key.size();
    std::string name = action_key.substr(pos, end - pos);
    const size_t paren = name.find(" (");
    if (paren != std::string::npos) name.resize(paren);
    if (!name.empty() && std::find(actions.begin(), actions.end(), name) != actions.end())
      return true;
    pos = end + 1;
  }
  return false;
}

void CropSampler::prepare_donors(const std::vector<TrainClip>& clips) {
  donor_pool_.clear();
  if (config_.mix_donor_actions.empty()) return;
  for (size_t i = 0; i < clips.size(); ++i)
    if (action_key_has(clips[i].action_key, config_.mix_donor_actions))
      donor_pool_.push_back(static_cast<int>(i));
  if (donor_pool_.empty()) {
    std::string names;
    for (const auto& a : config_.mix_donor_actions) names += (names.empty() ? "" : ", ") + a;
    throw_invalid(
        "training config: field \"data.mix_donor_actions\": no training clip has one "
        "of the actions " +
        names);
  }
}

void ClipOrder::reshuffle() {
  perm_.resize(static_cast<size_t>(n_));
  std::iota(perm_.begin(), perm_.end(), 0);
  Rng rng(seed_ * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(epoch_));
  std::shuffle(perm_.begin(), perm_.end(), rng);
}

int ClipOrder::next() {
  if (pos_ >= n_) {
    ++epoch_;
    pos_ = 0;
    reshuffle();
  }
  return perm_[static_cast<size_t>(pos_++)];
}

void ClipOrder::restore(int64_t epoch, int64_t pos) {
  if (epoch < 0 || pos < 0 || pos > n_)
    throw_format("data-loader position (epoch " + std::to_string(epoch) + ", position " +
                 std::to_string(pos) + ") does not fit " + std::to_string(n_) + " clips");
  epoch_ = epoch;
  pos_ = pos;
  reshuffle();
}

std::vector<int> epoch_slots(const std::vector<TrainClip>& clips, int min_clips, int max_repeat) {
  std::map<std::string, int> count;
  for (const TrainClip& c : clips) ++count[c.action_key];
  std::vector<int> slots;
  for (size_t i = 0; i < clips.size(); ++i) {
    const std::string& key = clips[i].action_key;
    const int n = count[key];
    int repeat = min_clips <= 0 || key.empty() || n >= min_clips
                     ? 1
                     : std::min(max_repeat, (min_clips + n - 1) / n);
    // A clip weighted below 1 (an artist's clip) gets its share of the visits, at least one.
    if (clips[i].weight < 1.0)
      repeat = std::max(1, static_cast<int>(std::lround(repeat * clips[i].weight)));
    for (int r = 0; r < repeat; ++r) slots.push_back(static_cast<int>(i));
  }
  return slots;
}

std::string rng_state(const Rng& rng) {
  std::ostringstream os;
  os << rng;
  return os.str();
}

void set_rng_state(Rng& rng, const std::string& state, const std::string& label) {
  std::istringstream is(state);
  is >> rng;
  if (is.fail()) throw_format(label + ": the random-generator state is not readable");
}

}  // namespace stmc::train
