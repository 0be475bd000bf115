#include "sampler/guided_denoiser.h"

#include <algorithm>
#include <optional>
#include <string>

#include "stmc/error.h"

namespace stmc::sampler {
namespace {

std::string shape_str(const torch::Tensor& t) {
  if (!t.defined()) return "undefined";
  std::string s = "(";
  for (int64_t i = 0; i < t.dim(); ++i) s += (i ? ", " : "") + std::to_string(t.size(i));
  return s + ")";
}

void check_tokens(const torch::Tensor& tx, const torch::Tensor& mask, int64_t n, const char* name) {
  if (!tx.defined() || tx.dim() != 3 || tx.size(0) != n) {
    throw_invalid(std::string("text conditioning: ") + name + " must be [" + std::to_string(n) +
                  ", K, D] (one row per crop), got " + shape_str(tx));
  }
  if (!mask.defined() || mask.dim() != 2 || mask.size(0) != n || mask.size(1) != tx.size(1)) {
    throw_invalid(std::string("text conditioning: ") + name + "_mask must be [" +
                  std::to_string(n) + ", " + std::to_string(tx.size(1)) + "], got " +
                  shape_str(mask));
  }
}

// [N, K, D] -> [N, K2, D] with zero rows (and false mask) appended.
torch::Tensor pad_tokens(const torch::Tensor& x, int64_t k) {
  if (x.size(1) == k) return x;
  return torch::constant_pad_nd(x, {0, 0, 0, k - x.size(1)}, 0);
}
torch::Tensor pad_mask(const torch::Tensor& m, int64_t k) {
  if (m.size(1) == k) return m;
  return torch::cat({m, torch::zeros({m.size(0), k - m.size(1)}, m.options())}, 1);
}

torch::Tensor to_i64(const std::vector<int64_t>& v) {
  return torch::tensor(v, torch::kInt64);
}

}  // namespace

GuidedDenoiser::GuidedDenoiser(Denoiser& denoiser, const CropTexts& texts, std::vector<int> lengths,
                               double guidance, const GroupingOptions& grouping)
    : denoiser_(denoiser), lengths_(std::move(lengths)), guidance_(guidance) {
  const int64_t n = static_cast<int64_t>(lengths_.size());
  check_tokens(texts.tx, texts.tx_mask, n, "tx");
  const bool with_uncond = guidance_ != 1.0;
  if (with_uncond) check_tokens(texts.tx_uncond, texts.tx_uncond_mask, n, "tx_uncond");
  if (with_uncond && texts.tx_uncond.size(2) != texts.tx.size(2)) {
    throw_invalid("text conditioning: tx " + shape_str(texts.tx) + " and tx_uncond " +
                  shape_str(texts.tx_uncond) + " differ in token width");
  }
  if (!texts.cond_is_uncond.empty() && static_cast<int64_t>(texts.cond_is_uncond.size()) != n) {
    throw_invalid("text conditioning: cond_is_uncond has " +
                  std::to_string(texts.cond_is_uncond.size()) + " entries for " +
                  std::to_string(n) + " crops");
  }
  cond_is_uncond_ = texts.cond_is_uncond;
  if (cond_is_uncond_.empty()) cond_is_uncond_.assign(n, false);

  // Cond rows are text rows 0..N-1, uncond rows N..2N-1 of one token table.
  torch::Tensor all_tx, all_mask;  // [2N, K, D], [2N, K]
  if (with_uncond) {
    const int64_t k = std::max(texts.tx.size(1), texts.tx_uncond.size(1));
    all_tx = torch::cat({pad_tokens(texts.tx.to(torch::kFloat32), k),
                         pad_tokens(texts.tx_uncond.to(torch::kFloat32), k)},
                        0);
    all_mask = torch::cat({pad_mask(texts.tx_mask.to(torch::kBool), k),
                           pad_mask(texts.tx_uncond_mask.to(torch::kBool), k)},
                          0);
  } else {
    all_tx = texts.tx.to(torch::kFloat32);
    all_mask = texts.tx_mask.to(torch::kBool);
  }

  groups_ = group_rows(make_rows(lengths_, with_uncond, cond_is_uncond_), grouping);
  for (const ForwardGroup& g : groups_) {
    Packed p;
    p.length = g.padded_length;
    std::vector<int64_t> crop_ids, text_ids, cond_pos, cond_crops, uncond_pos, uncond_crops;
    std::vector<int64_t> lens;
    for (size_t r = 0; r < g.rows.size(); ++r) {
      const BatchRow& row = g.rows[r];
      crop_ids.push_back(row.crop);
      text_ids.push_back(row.uncond ? n + row.crop : row.crop);
      lens.push_back(row.length);
      (row.uncond ? uncond_pos : cond_pos).push_back(static_cast<int64_t>(r));
      (row.uncond ? uncond_crops : cond_crops).push_back(row.crop);
    }
    p.crop_ids = to_i64(crop_ids);
    const torch::Tensor text_idx = to_i64(text_ids);
    p.tx = all_tx.index_select(0, text_idx).contiguous();         // [R, K, D]
    p.tx_mask = all_mask.index_select(0, text_idx).contiguous();  // [R, K]
    p.mask =
        torch::arange(p.length, torch::kInt64).unsqueeze(0) < to_i64(lens).unsqueeze(1);  // [R, Lg]
    p.cond_pos = to_i64(cond_pos);
    p.cond_crops = to_i64(cond_crops);
    p.uncond_pos = to_i64(uncond_pos);
    p.uncond_crops = to_i64(uncond_crops);
    packed_.push_back(std::move(p));
  }
  lengths_t_ = to_i64(std::vector<int64_t>(lengths_.begin(), lengths_.end()));  // [N]
}

torch::Tensor Denoiser::forward_differentiable(const DenoiserInput&) {
  throw Error(ErrorCode::kUnsupported,
              "this denoiser has no differentiable forward (reconstruction guidance needs one)");
}

torch::Tensor GuidedDenoiser::operator()(const torch::Tensor& crops, int t, bool differentiable) {
  const int64_t n = n_crops();
  if (crops.dim() != 3 || crops.size(0) != n) {
    throw_internal("GuidedDenoiser: crops must be [" + std::to_string(n) + ", L, F], got " +
                   shape_str(crops));
  }
  const int64_t l_max = crops.size(1), f = crops.size(2);
  for (int len : lengths_) {
    if (len > l_max) throw_internal("GuidedDenoiser: crop batch shorter than a crop");
  }
  std::optional<torch::NoGradGuard> no_grad;
  if (!differentiable) no_grad.emplace();
  torch::Tensor cond = torch::zeros({n, l_max, f}, crops.options());    // [N, Lmax, F]
  torch::Tensor uncond = torch::zeros({n, l_max, f}, crops.options());  // [N, Lmax, F]
  for (const Packed& p : packed_) {
    const int64_t rows = p.crop_ids.size(0);
    DenoiserInput in;
    in.x = crops.index_select(0, p.crop_ids)
               .narrow(1, 0, p.length)
               .masked_fill(p.mask.logical_not().unsqueeze(2), 0.0f)
               .contiguous();                                            // [R, Lg, F]
    in.mask = p.mask;                                                    // [R, Lg]
    in.t = torch::full({rows}, static_cast<int64_t>(t), torch::kInt64);  // [R]
    in.tx = p.tx;                                                        // [R, K, D]
    in.tx_mask = p.tx_mask;                                              // [R, K]
    torch::Tensor out = differentiable ? denoiser_.forward_differentiable(in)
                                       : denoiser_.forward(in);  // [R, Lg, F]
    if (out.dim() != 3 || out.size(0) != rows || out.size(1) != p.length || out.size(2) != f) {
      throw_internal("denoiser returned " + shape_str(out) + " for an input " + shape_str(in.x));
    }
    out = torch::constant_pad_nd(out.to(torch::kFloat32), {0, 0, 0, l_max - p.length}, 0);
    if (p.cond_pos.numel() > 0) {
      cond.index_copy_(0, p.cond_crops, out.index_select(0, p.cond_pos));
    }
    if (p.uncond_pos.numel() > 0) {
      uncond.index_copy_(0, p.uncond_crops, out.index_select(0, p.uncond_pos));
    }
  }
  torch::Tensor x0;  // [N, Lmax, F]
  if (guidance_ == 1.0) {
    x0 = cond;
  } else {
    // Crops whose two passes are one forward: u := c, so u + w(c − u) = c exactly.
    std::vector<int64_t> same;
    for (int64_t k = 0; k < n; ++k) {
      if (cond_is_uncond_[k]) same.push_back(k);
    }
    if (!same.empty()) {
      const torch::Tensor idx = to_i64(same);
      uncond.index_copy_(0, idx, cond.index_select(0, idx));
    }
    // The reference: output = out_u + w * (output - out_u).
    x0 = uncond + static_cast<float>(guidance_) * (cond - uncond);
  }
  // Zero beyond each crop's length: the denoiser's padded frames are unspecified.
  const torch::Tensor valid =
      torch::arange(l_max, torch::kInt64).unsqueeze(0) < lengths_t_.unsqueeze(1);  // [N, Lmax]
  return x0.masked_fill(valid.logical_not().unsqueeze(2), 0.0f);
}

}  // namespace stmc::sampler
