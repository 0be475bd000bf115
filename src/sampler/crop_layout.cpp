#include "sampler/crop_layout.h"

#include <algorithm>
#include <set>
#include <string>

#include "motion/body_part_features.h"
#include "stmc/error.h"

namespace stmc::sampler {
namespace {

std::string where(int seq, int bp, const char* list, size_t entry) {
  return "timeline " + std::to_string(seq) + ", " + std::string(kBodyPartNames[bp]) + ", " + list +
         "[" + std::to_string(entry) + "]";
}

torch::Tensor to_i64(const std::vector<int64_t>& v) {
  return torch::tensor(v, torch::kInt64);
}

}  // namespace

BodyPartFeatures smplrifke_body_part_features() {
  BodyPartFeatures f;
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    f[bp] = motion::body_part_feature_indices(static_cast<BodyPart>(bp));
  }
  return f;
}

CropLayout::CropLayout(const std::vector<Plan>& plans, const BodyPartFeatures& features,
                       int n_features)
    : n_seq_(static_cast<int>(plans.size())), n_features_(n_features) {
  if (plans.empty()) throw_invalid("sampler: no timeline to sample");
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    std::set<int> seen;
    for (int f : features[bp]) {
      if (f < 0 || f >= n_features || !seen.insert(f).second) {
        throw_invalid("body-part feature table: " + std::string(kBodyPartNames[bp]) +
                      " has feature " + std::to_string(f) + " (out of range 0.." +
                      std::to_string(n_features - 1) + " or repeated)");
      }
    }
  }
  // Crops of every timeline, flattened with per-timeline offsets (the reference's running
  // batch offset in combine_features_intervals).
  for (int i = 0; i < n_seq_; ++i) {
    const Plan& p = plans[i];
    const std::string tl = "timeline " + std::to_string(i);
    if (p.max_t < 1) throw_invalid(tl + ": max_t must be >= 1");
    if (p.lengths.size() != p.all_intervals.size() || p.texts.size() != p.all_intervals.size()) {
      throw_invalid(tl + ": all_intervals, lengths and texts must have the same size");
    }
    if (p.all_intervals.empty()) throw_invalid(tl + ": the plan has no crop");
    offsets_.push_back(static_cast<int>(lengths_.size()));
    max_t_.push_back(p.max_t);
    n_frames_ = std::max(n_frames_, p.max_t);
    const size_t n_texts = p.all_intervals.size() - static_cast<size_t>(std::max(p.n_uncond, 0));
    for (size_t k = 0; k < p.all_intervals.size(); ++k) {
      const FrameSpan& iv = p.all_intervals[k];
      if (iv.start < 0 || iv.end > p.max_t || iv.end < iv.start || p.lengths[k] != iv.length()) {
        throw_invalid(tl + ": crop " + std::to_string(k) + " [" + std::to_string(iv.start) + ", " +
                      std::to_string(iv.end) + ") does not fit [0, max_t) or its length " +
                      std::to_string(p.lengths[k]));
      }
      lengths_.push_back(iv.length());
      is_transition_.push_back(k >= n_texts);
    }
  }
  const int n = n_crops();
  max_len_ = *std::max_element(lengths_.begin(), lengths_.end());
  const int64_t l_max = max_len_;

  std::vector<int64_t> src(static_cast<size_t>(n) * l_max, 0);
  std::vector<uint8_t> valid(src.size(), 0);
  for (int i = 0; i < n_seq_; ++i) {
    const Plan& p = plans[i];
    for (size_t k = 0; k < p.all_intervals.size(); ++k) {
      const int c = offsets_[i] + static_cast<int>(k);
      for (int j = 0; j < p.all_intervals[k].length(); ++j) {
        src[c * l_max + j] = static_cast<int64_t>(i) * n_frames_ + p.all_intervals[k].start + j;
        valid[c * l_max + j] = 1;
      }
    }
  }
  crop_src_ = to_i64(src);
  crop_valid_ = torch::tensor(std::vector<int64_t>(valid.begin(), valid.end()), torch::kInt64)
                    .to(torch::kBool)
                    .view({n, l_max});

  // Net weights [N, Lmax, F] from the signed entries.
  std::vector<float> w(static_cast<size_t>(n) * l_max * n_features, 0.0f);
  std::vector<uint8_t> driven(w.size(), 0);  // touched by an entry, whatever the net sign
  for (int i = 0; i < n_seq_; ++i) {
    const Plan& p = plans[i];
    for (int bp = 0; bp < kNumBodyParts; ++bp) {
      for (int pass = 0; pass < 2; ++pass) {
        const auto& list = pass == 0 ? p.bp_info[bp] : p.bp_trans_info[bp];
        const char* name = pass == 0 ? "bp_info" : "bp_trans_info";
        const float sign = pass == 0 ? 1.0f : -1.0f;
        for (size_t e = 0; e < list.size(); ++e) {
          const CropInfo& ci = list[e];
          if (ci.index < 0 || ci.index >= static_cast<int>(p.all_intervals.size())) {
            throw_invalid(where(i, bp, name, e) + ": crop index " + std::to_string(ci.index) +
                          " out of range");
          }
          const FrameSpan& iv = p.all_intervals[ci.index];
          if (ci.crop.start < 0 || ci.crop.end > iv.length() || ci.crop.end < ci.crop.start ||
              ci.out.length() != ci.crop.length() || ci.out.start - ci.crop.start != iv.start ||
              ci.out.start < 0 || ci.out.end > p.max_t) {
            throw_invalid(where(i, bp, name, e) + ": out [" + std::to_string(ci.out.start) + ", " +
                          std::to_string(ci.out.end) + ") and crop [" +
                          std::to_string(ci.crop.start) + ", " + std::to_string(ci.crop.end) +
                          ") do not match crop " + std::to_string(ci.index));
          }
          const int c = offsets_[i] + ci.index;
          for (int j = ci.crop.start; j < ci.crop.end; ++j) {
            const size_t at = (static_cast<size_t>(c) * l_max + j) * n_features;
            for (int f : features[bp]) {
              w[at + f] += sign;
              driven[at + f] = 1;
            }
          }
        }
      }
      for (const CropInfo& ci : p.bp_trans_info_lerp[bp]) {
        if (ci.out.start < 0 || ci.out.end > p.max_t) {
          throw_invalid("timeline " + std::to_string(i) + ", " + std::string(kBodyPartNames[bp]) +
                        ": bp_trans_info_lerp window outside [0, max_t)");
        }
        if (ci.out.length() <= 0) continue;
        lerp_.push_back({i, ci.out.start, ci.out.end,
                         to_i64(std::vector<int64_t>(features[bp].begin(), features[bp].end()))});
      }
    }
  }
  // Keep only rows that contribute to the combine.
  std::vector<int64_t> comb_src, comb_dst;
  std::vector<float> comb_w;
  for (int i = 0; i < n_seq_; ++i) {
    for (size_t k = 0; k < plans[i].all_intervals.size(); ++k) {
      const int c = offsets_[i] + static_cast<int>(k);
      for (int j = 0; j < lengths_[c]; ++j) {
        const float* row = &w[(static_cast<size_t>(c) * l_max + j) * n_features];
        if (std::all_of(row, row + n_features, [](float v) { return v == 0.0f; })) continue;
        comb_src.push_back(static_cast<int64_t>(c) * l_max + j);
        comb_dst.push_back(src[c * l_max + j]);
        comb_w.insert(comb_w.end(), row, row + n_features);
      }
    }
  }
  driven_ = torch::tensor(std::vector<int64_t>(driven.begin(), driven.end()), torch::kInt64)
                .to(torch::kBool)
                .view({n, l_max, n_features});
  comb_src_ = to_i64(comb_src);
  comb_dst_ = to_i64(comb_dst);
  comb_w_ = torch::tensor(comb_w, torch::kFloat32)
                .view({static_cast<int64_t>(comb_src.size()), n_features});
}

torch::Tensor CropLayout::crop(const torch::Tensor& x) const {
  const int64_t n = n_crops(), l_max = max_len_, f = n_features_;
  torch::Tensor flat = x.reshape({static_cast<int64_t>(n_seq_) * n_frames_, f});  // [S*T, F]
  return flat.index_select(0, crop_src_)
      .view({n, l_max, f})
      .masked_fill(crop_valid_.logical_not().unsqueeze(2), 0.0f);  // [N, Lmax, F]
}

torch::Tensor CropLayout::combine(const torch::Tensor& crops) const {
  const int64_t f = n_features_;
  if (crops.dim() != 3 || crops.size(0) != n_crops() || crops.size(1) != max_len_ ||
      crops.size(2) != f) {
    throw_internal("CropLayout::combine: unexpected crop batch shape");
  }
  // A plain loop: index_add_ over rows is a slow per-row path on CPU in libtorch 1.13, and this
  // is R x F multiply-adds (R ~ a thousand rows).
  const torch::Tensor src = crops.to(torch::kFloat32).contiguous();           // [N, Lmax, F]
  torch::Tensor out = torch::zeros({n_seq_, n_frames_, f}, torch::kFloat32);  // [S, T, F]
  const float* in = src.data_ptr<float>();
  float* dst = out.data_ptr<float>();
  const float* w = comb_w_.data_ptr<float>();
  const int64_t* rs = comb_src_.data_ptr<int64_t>();
  const int64_t* rd = comb_dst_.data_ptr<int64_t>();
  const int64_t n_rows = comb_src_.numel();
  for (int64_t r = 0; r < n_rows; ++r) {
    const float* a = in + rs[r] * f;
    const float* wr = w + r * f;
    float* o = dst + rd[r] * f;
    for (int64_t k = 0; k < f; ++k) o[k] += wr[k] * a[k];
  }
  return out;
}

torch::Tensor CropLayout::combine_differentiable(const torch::Tensor& crops) const {
  const int64_t f = n_features_;
  if (crops.dim() != 3 || crops.size(0) != n_crops() || crops.size(1) != max_len_ ||
      crops.size(2) != f) {
    throw_internal("CropLayout::combine_differentiable: unexpected crop batch shape");
  }
  const torch::Tensor rows = crops.reshape({-1, f}).index_select(0, comb_src_) * comb_w_;
  return torch::zeros({static_cast<int64_t>(n_seq_) * n_frames_, f}, crops.options())
      .index_add(0, comb_dst_, rows)
      .view({n_seq_, n_frames_, f});
}

torch::Tensor CropLayout::lerp_transitions(const torch::Tensor& x) const {
  torch::Tensor out = x.clone();  // [S, T, F]
  for (const LerpWindow& win : lerp_) {
    const int64_t d = win.end - win.start;
    torch::Tensor src = x[win.seq];                                            // [T, F]
    torch::Tensor v0 = src[win.start].index_select(0, win.features);           // [nf]
    torch::Tensor v1 = src[win.end - 1].index_select(0, win.features);         // [nf]
    torch::Tensor w = torch::linspace(1.0, 0.0, d, x.options()).unsqueeze(1);  // [D, 1]
    torch::Tensor ramp = v0.unsqueeze(0) * w + v1.unsqueeze(0) * (1 - w);      // [D, nf]
    out[win.seq].narrow(0, win.start, d).index_copy_(1, win.features, ramp);
  }
  return out;
}

}  // namespace stmc::sampler
