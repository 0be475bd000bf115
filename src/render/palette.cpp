#include "render/palette.h"

#include <algorithm>
#include <limits>

namespace stmc::render {

namespace {

constexpr int kBins = 32 * 32 * 32;

struct Cell {
  uint32_t key;  // r5 << 10 | g5 << 5 | b5
  uint64_t count;
  int channel(int c) const { return static_cast<int>((key >> (10 - 5 * c)) & 31); }
};

// A box of histogram cells [begin, end) in `cells`.
struct Box {
  size_t begin, end;
  uint64_t weight;
  int widest_channel;
  int range;
};

Box make_box(const std::vector<Cell>& cells, size_t begin, size_t end) {
  Box b{begin, end, 0, 0, -1};
  int lo[3] = {31, 31, 31}, hi[3] = {0, 0, 0};
  for (size_t i = begin; i < end; ++i) {
    b.weight += cells[i].count;
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], cells[i].channel(c));
      hi[c] = std::max(hi[c], cells[i].channel(c));
    }
  }
  for (int c = 0; c < 3; ++c)
    if (hi[c] - lo[c] > b.range) {
      b.range = hi[c] - lo[c];
      b.widest_channel = c;
    }
  return b;
}

}  // namespace

Palette Palette::from_pictures(const std::vector<Picture>& samples, int max_colours) {
  max_colours = std::clamp(max_colours, 1, kMaxColours);
  std::vector<uint64_t> hist(kBins, 0);
  for (const Picture& p : samples)
    for (size_t i = 0; i + 2 < p.rgb.size(); i += 3)
      ++hist[(static_cast<size_t>(p.rgb[i] >> 3) << 10) |
             (static_cast<size_t>(p.rgb[i + 1] >> 3) << 5) | (p.rgb[i + 2] >> 3)];
  std::vector<Cell> cells;
  for (uint32_t k = 0; k < kBins; ++k)
    if (hist[k]) cells.push_back({k, hist[k]});
  if (cells.empty()) cells.push_back({0, 1});

  // Median cut: split the box with the widest channel range at its weighted median until there
  // are max_colours boxes or no box can be split.
  std::vector<Box> boxes = {make_box(cells, 0, cells.size())};
  while (static_cast<int>(boxes.size()) < max_colours) {
    size_t pick = boxes.size();
    for (size_t i = 0; i < boxes.size(); ++i) {
      if (boxes[i].range <= 0) continue;
      // Heavy and wide boxes first: the error a box adds grows with both.
      if (pick == boxes.size() || boxes[i].weight * static_cast<uint64_t>(boxes[i].range) >
                                      boxes[pick].weight * static_cast<uint64_t>(boxes[pick].range))
        pick = i;
    }
    if (pick == boxes.size()) break;
    const Box b = boxes[pick];
    const int c = b.widest_channel;
    std::sort(cells.begin() + static_cast<std::ptrdiff_t>(b.begin),
              cells.begin() + static_cast<std::ptrdiff_t>(b.end),
              [c](const Cell& x, const Cell& y) { return x.channel(c) < y.channel(c); });
    uint64_t acc = 0;
    size_t mid = b.begin + 1;
    for (size_t i = b.begin; i < b.end - 1; ++i) {
      acc += cells[i].count;
      mid = i + 1;
      if (2 * acc >= b.weight) break;
    }
    boxes[pick] = make_box(cells, b.begin, mid);
    boxes.push_back(make_box(cells, mid, b.end));
  }

  Palette pal;
  for (const Box& b : boxes) {
    double sum[3] = {0, 0, 0};
    for (size_t i = b.begin; i < b.end; ++i)
      for (int c = 0; c < 3; ++c) sum[c] += cells[i].count * (cells[i].channel(c) * 8 + 4.0);
    std::array<uint8_t, 3> col{};
    for (int c = 0; c < 3; ++c)
      col[static_cast<size_t>(c)] =
          static_cast<uint8_t>(std::clamp(sum[c] / static_cast<double>(b.weight), 0.0, 255.0));
    pal.colours_.push_back(col);
  }
  // Nearest palette colour for every 5-bit cell (32768 x <= 256 distances, a few ms).
  pal.lookup_.resize(kBins);
  for (int k = 0; k < kBins; ++k) {
    const int r = ((k >> 10) & 31) * 8 + 4, g = ((k >> 5) & 31) * 8 + 4, bl = (k & 31) * 8 + 4;
    int best = 0, best_d = std::numeric_limits<int>::max();
    for (size_t i = 0; i < pal.colours_.size(); ++i) {
      const int dr = r - pal.colours_[i][0], dg = g - pal.colours_[i][1],
                db = bl - pal.colours_[i][2];
      const int d = dr * dr + dg * dg + db * db;
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    pal.lookup_[static_cast<size_t>(k)] = static_cast<uint8_t>(best);
  }
  return pal;
}

}  // namespace stmc::render
