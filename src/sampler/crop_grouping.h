// How the crops of one denoising step are packed into denoiser forwards (torch-free).
//
// The reference runs one forward for all crops padded to the longest one, then a second one for
// the unconditional pass (spec §3). Here every (crop, pass) pair is a row; rows are sorted by
// length and cut into at most `max_groups` contiguous groups so that the short transition crops
// (l frames) do not pay for the longest text crop's padding. The cond and uncond rows of a crop
// have the same length, so both CFG passes land in the same forward.
#pragma once

#include <vector>

namespace stmc::sampler {

enum class GroupingPolicy {
  kSingleBatch,  // one forward with every row, padded to the longest (the reference's padding)
  kByLength,     // up to max_groups forwards, cut where it saves the most padded frames
};

struct GroupingOptions {
  GroupingPolicy policy = GroupingPolicy::kByLength;
  int max_groups = 2;
  // A cut must save more than this many padded frames: one more forward has a fixed cost
  // (kernel launches, small GEMMs), worth roughly this many frames of work.
  int min_saving_frames = 16;
  // kByLength: a group of more padded frames (rows x padded length) is run as several forwards
  // of at most this many: long timelines (hundreds of crops) then cost linear time and bounded
  // memory, where one huge batch made every step's activations fresh page-faulted allocations.
  // Short timelines (an MTT step is ~2,300 frames) are one or two forwards, as before.
  int max_group_frames = 16384;
};

// One pass of a crop: `crop` indexes the crop batch, `uncond` selects the text.
struct BatchRow {
  int crop = 0;
  bool uncond = false;
  int length = 0;
};

struct ForwardGroup {
  std::vector<BatchRow> rows;
  int padded_length = 0;  // max length of its rows
};

struct GroupingStats {
  long long real_frames = 0;    // Σ row lengths
  long long padded_frames = 0;  // Σ groups rows × padded_length (what the forwards process)
  int forwards = 0;             // per denoising step
  // Share of processed frames that are padding: (padded − real) / padded; 0 when empty.
  double waste() const;
};

// The rows of one step: a cond row per crop, plus an uncond row per crop unless `with_uncond`
// is false (guidance 1) or `cond_is_uncond[k]` is true (the crop's text is the empty text, as
// for transitions, where both passes are the same forward). Rows of length 0 are dropped: no
// frame reads them (l = 0 transitions).
std::vector<BatchRow> make_rows(const std::vector<int>& lengths, bool with_uncond,
                                const std::vector<bool>& cond_is_uncond);

std::vector<ForwardGroup> group_rows(std::vector<BatchRow> rows, const GroupingOptions& options);

GroupingStats grouping_stats(const std::vector<ForwardGroup>& groups);

}  // namespace stmc::sampler
