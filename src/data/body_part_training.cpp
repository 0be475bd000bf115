#include "data/body_part_training.h"

#include <random>
#include <set>
#include <sstream>

#include "core/file_util.h"
#include "data/caption_catalogue.h"
#include "data/captions.h"
#include "data/clip_index.h"
#include "stmc/error.h"
#include "stmc/timeline.h"

namespace stmc::data {
namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

// The sides an action's templates can be rendered with.
std::vector<data::Side> sides_of(const data::ActionTemplates& t) {
  if (!t.handed) return {data::Side::kNone};
  return {data::Side::kLeft, data::Side::kRight, data::Side::kBoth, data::Side::kUnknown};
}

void add_captions(const data::ClipLabel& label, uint64_t seed, int n,
                  std::vector<text::LabelledText>* out) {
  std::vector<data::Caption> caps;
  try {
    caps = data::make_captions(label, seed, n);
  } catch (const Error&) {
    return;  // a side this action's templates cannot render
  }
  for (const auto& c : caps) {
    out->push_back({c.text, c.parts});
    const auto m = data::mirror_caption(c);
    out->push_back({m.text, m.parts});
  }
}

}  // namespace

DatasetTexts dataset_labelled_texts(const std::string& data_dir) {
  // One reader of a dataset folder's index.json (src/data/clip_index.h).
  const ClipIndex index = ClipIndex::load(data_dir);
  DatasetTexts out;
  for (const IndexedClip& clip : index.clips) {
    const bool free_text_only = clip.action_key.empty();  // no parsed action: free text
    for (const ClipCaption& cap : clip.captions) {
      if (free_text_only) {
        ++out.skipped_free_text;
        continue;
      }
      if (cap.parts == 0)
        throw_format(data_dir + "/index.json: clip " + clip.id + ": caption \"" + cap.text +
                     "\" names no body parts (\"parts\")");
      (clip.split == "train" ? out.train : out.held_out).push_back({cap.text, cap.parts});
    }
  }
  return out;
}

std::vector<text::LabelledText> catalogue_labelled_texts(uint64_t seed, int per_label,
                                                         int n_pairs) {
  std::vector<text::LabelledText> out;
  const auto& acts = data::action_templates();
  uint64_t s = seed;
  for (const auto& t : acts)
    for (const auto side : sides_of(t)) {
      data::ClipLabel label;
      label.source = "catalogue";
      label.actions.push_back({t.key, side, 0});
      add_captions(label, s++, per_label, &out);
    }
  // Pairs of actions, in the catalogue's own joiners ("and then", "while", ...).
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ull);
  for (int i = 0; i < n_pairs; ++i) {
    data::ClipLabel label;
    label.source = "catalogue";
    for (int k = 0; k < 2; ++k) {
      const auto& t = acts[static_cast<size_t>(rng() % acts.size())];
      const auto sides = sides_of(t);
      label.actions.push_back({t.key, sides[static_cast<size_t>(rng() % sides.size())], 0});
    }
    add_captions(label, s++, 2, &out);
  }
  return out;
}

std::vector<text::LabelledText> unique_labelled_texts(const std::vector<text::LabelledText>& v) {
  std::set<std::pair<std::string, int>> seen;
  std::vector<text::LabelledText> out;
  for (const auto& e : v)
    if (seen.insert({e.text, e.parts}).second) out.push_back(e);
  return out;
}

std::vector<text::LabelledText> read_labelled_texts(const std::string& path) {
  std::istringstream in(core::read_file(path));
  std::vector<text::LabelledText> out;
  std::string line;
  int ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (trim(line).empty()) continue;
    std::vector<std::string> fields;
    size_t pos = 0;
    while (true) {
      const size_t h = line.find('#', pos);
      fields.push_back(
          trim(line.substr(pos, h == std::string::npos ? std::string::npos : h - pos)));
      if (h == std::string::npos) break;
      pos = h + 1;
    }
    const std::string where = path + ":" + std::to_string(ln);
    if (fields[0].empty()) throw_invalid(where + ": empty text before '#'");
    text::LabelledText e{fields[0], 0};
    for (size_t k = 1; k < fields.size(); ++k) {
      const auto bp = body_part_from_name(fields[k]);
      if (!bp)
        throw_invalid(where + ": unknown body part '" + fields[k] +
                      "' (use left arm, right arm, legs, head, spine)");
      e.parts |= body_part_bit(*bp);
    }
    if (e.parts == 0)
      throw_invalid(where + ": no body part after the text (write 'text # legs # spine')");
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace stmc::data
