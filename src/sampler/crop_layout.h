// The crops of a batch of plans and their stitching (spec §3 steps 1 and 4, reference
// combine_features_intervals and interpolate_intervals), precomputed as gather/scatter maps so a
// step costs one index_select for the crops and one index_add for the combine.
//
// Crop k of timeline i covers frames all_intervals[k] of that timeline. A bp_info entry adds
// crop[k][crop.s:crop.e, features of bp] into x0[i, out.s:out.e, same features]; a bp_trans_info
// entry subtracts. Because out.s − crop.s is the crop's start frame for every entry (how the plan
// is built, checked here), the combine is one signed weight per (crop, frame, feature).
#pragma once

#include <torch/torch.h>

#include <vector>

#include "stmc/plan.h"

namespace stmc::sampler {

// Feature indices (into the F = 205 features) of each body part, in BodyPart order. Owned by the
// motion module (BP_INDEXES["smplrifke"]); the sampler only takes it as an argument.
using BodyPartFeatures = PerBodyPart<std::vector<int>>;

// The smplrifke table of the motion module (motion/body_part_features.h), as the sampler takes it.
BodyPartFeatures smplrifke_body_part_features();

class CropLayout {
 public:
  // Validates the plans (interval/length/index consistency) and the feature table; errors are
  // Error(kInvalidInput) naming the timeline, body part and entry.
  CropLayout(const std::vector<Plan>& plans, const BodyPartFeatures& features, int n_features);

  int n_seq() const { return n_seq_; }
  int n_frames() const { return n_frames_; }  // max over max_t: timelines are padded to it
  int n_features() const { return n_features_; }
  int n_crops() const { return static_cast<int>(lengths_.size()); }
  int max_crop_length() const { return max_len_; }
  const std::vector<int>& lengths() const { return lengths_; }  // per crop, all timelines
  const std::vector<int>& offsets() const { return offsets_; }  // first crop of each timeline
  const std::vector<int>& max_t() const { return max_t_; }
  // Per crop: a transition crop (index >= number of texts), conditioned on "" in both passes.
  const std::vector<bool>& is_transition() const { return is_transition_; }

  // [N, Lmax, F] bool: the (frame, feature) places of each crop that an entry of the combine
  // reads (the body parts the crop drives there, or a transition subtracts).
  const torch::Tensor& driven() const { return driven_; }
  // x [n_seq, n_frames, F] -> crops [N, Lmax, F], zero beyond each crop's length.
  torch::Tensor crop(const torch::Tensor& x) const;
  // crops [N, Lmax, F] -> x0 [n_seq, n_frames, F]: Σ bp_info − Σ bp_trans_info; frames that no
  // entry covers (>= max_t of a shorter timeline) are 0.
  torch::Tensor combine(const torch::Tensor& crops) const;
  // The same sum in libtorch ops (index_add), differentiable in `crops`; combine() is the fast
  // plain loop.
  torch::Tensor combine_differentiable(const torch::Tensor& crops) const;
  // SINC-lerp (interpolate_intervals): in every bp_trans_info_lerp window [s, e) of D frames the
  // body part's features become x[s]·w + x[e−1]·(1 − w), w = linspace(1, 0, D), read from the
  // input and written to a copy. x [n_seq, n_frames, F] -> same.
  torch::Tensor lerp_transitions(const torch::Tensor& x) const;

 private:
  struct LerpWindow {
    int seq = 0, start = 0, end = 0;
    torch::Tensor features;  // [n_bp_features] int64
  };

  int n_seq_ = 0, n_frames_ = 0, n_features_ = 0, max_len_ = 0;
  std::vector<int> lengths_, offsets_, max_t_;
  std::vector<bool> is_transition_;
  torch::Tensor crop_src_;    // [N * Lmax] int64: row of x.view(n_seq * n_frames, F)
  torch::Tensor crop_valid_;  // [N, Lmax] bool
  torch::Tensor driven_;      // [N, Lmax, F] bool
  torch::Tensor comb_src_;    // [R] int64: row of crops.view(N * Lmax, F)
  torch::Tensor comb_dst_;    // [R] int64: row of x0.view(n_seq * n_frames, F)
  torch::Tensor comb_w_;      // [R, F] float32: net sign of each (row, feature)
  std::vector<LerpWindow> lerp_;
};

}  // namespace stmc::sampler
