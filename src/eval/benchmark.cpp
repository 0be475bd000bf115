#include "eval/benchmark.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/file_util.h"
#include "core/json_input.h"
#include "core/py_random.h"
#include "stmc/error.h"

namespace stmc::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

// Box–Muller on the Python-compatible uniform stream: portable across standard libraries
// (std::normal_distribution is implementation-defined), so the benchmark is the same everywhere.
double gauss(core::PyRandom& rng, double mean, double std) {
  const double u1 = 1.0 - rng.random(), u2 = rng.random();
  return mean + std * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}
double round2(double x) {
  return std::round(x * 100.0) / 100.0;
}
int weighted_pick(core::PyRandom& rng, const std::vector<double>& w) {
  double total = 0;
  for (double x : w) total += x;
  double r = rng.random() * total;
  for (size_t i = 0; i < w.size(); ++i) {
    if (r < w[i]) return static_cast<int>(i);
    r -= w[i];
  }
  return static_cast<int>(w.size()) - 1;
}
double text_weight(BodyPartSet parts) {  // BP_WEIGHTS of the reference sampler: legs 3, others 1
  double w = 0;
  for (int b = 0; b < kNumBodyParts; ++b)
    if (has_body_part(parts, static_cast<BodyPart>(b)))
      w += static_cast<BodyPart>(b) == BodyPart::kLegs ? 3.0 : 1.0;
  return w;
}

json parts_json(BodyPartSet parts) {
  return json(body_part_names(parts));
}
BodyPartSet parts_from_json(const json& j, const std::string& where) {
  BodyPartSet s = 0;
  for (const auto& p : j) {
    const auto bp = body_part_from_name(p.get<std::string>());
    if (!bp) throw_format(where + ": unknown body part \"" + p.get<std::string>() + "\"");
    s |= body_part_bit(*bp);
  }
  return s;
}

}  // namespace

std::vector<AtomicText> read_atomic_texts(const std::string& path) {
  std::istringstream in(core::read_file(path));
  std::vector<AtomicText> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (trim(line).empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, '#')) f.push_back(trim(x));
    AtomicText t;
    t.text = f[0];
    if (t.text.empty()) throw_invalid(path + ":" + std::to_string(n) + ": empty text");
    for (size_t i = 1; i < f.size(); ++i) {
      const auto bp = body_part_from_name(f[i]);
      if (!bp)
        throw_invalid(path + ":" + std::to_string(n) + ": unknown body part \"" + f[i] +
                      "\" (use left arm, right arm, legs, head, spine)");
      t.parts |= body_part_bit(*bp);
    }
    if (t.parts == 0)
      throw_invalid(path + ":" + std::to_string(n) + ": \"" + t.text + "\" names no body part");
    out.push_back(std::move(t));
  }
  if (out.empty()) throw_invalid(path + ": no atomic texts");
  return out;
}

std::string TextCoverage::reason() const {
  if (covered()) return "";
  if (action_key.empty()) return "no caption in the data";
  return "no test clip of \"" + action_key + "\"";
}

std::vector<TextCoverage> text_coverage(const data::ClipIndex& index,
                                        const std::vector<AtomicText>& texts, int max_gt_frames) {
  std::vector<TextCoverage> out;
  for (const AtomicText& t : texts) {
    TextCoverage c;
    c.text = t;
    std::map<std::string, int> keys;
    for (const data::IndexedClip& clip : index.clips)
      for (const data::ClipCaption& cap : clip.captions)
        if (cap.text == t.text) {
          ++keys[clip.action_key];
          ++c.caption_clips;
          break;
        }
    int best = 0;
    for (const auto& [k, n] : keys)  // map order: ties go to the first key alphabetically
      if (n > best) best = n, c.action_key = k;
    if (!c.action_key.empty())
      for (const data::IndexedClip& clip : index.clips) {
        if (clip.split != "test" || clip.reversed || clip.action_key != c.action_key) continue;
        const int len = std::min(clip.n_frames, max_gt_frames);
        const int start = (clip.n_frames - len) / 2;
        c.ground_truth.push_back({clip.id, start, start + len});
      }
    out.push_back(std::move(c));
  }
  return out;
}

std::vector<Timeline> sample_mtt_timelines(const std::vector<AtomicText>& texts,
                                           const MttRecipe& r) {
  if (texts.size() < 3) throw_invalid("make-benchmark: need at least 3 atomic texts");
  if (r.count < 1) throw_invalid("make-benchmark: --count must be positive");
  core::PyRandom rng(static_cast<int64_t>(r.seed));
  std::vector<double> w;
  for (const auto& t : texts) w.push_back(text_weight(t.parts));
  auto duration = [&] {
    return round2(std::clamp(gauss(rng, r.mean_s, r.std_s), r.min_s, r.max_s));
  };
  std::vector<Timeline> out;
  int attempts = 0;
  while (static_cast<int>(out.size()) < r.count) {
    if (++attempts > 100 * r.count)
      throw_invalid(
          "make-benchmark: the atomic texts' body parts leave no complementary text "
          "for the second track");
    const int a = weighted_pick(rng, w);
    int b = weighted_pick(rng, w);
    while (b == a) b = weighted_pick(rng, w);
    const double d1 = duration(), d2 = duration();
    // left (under A), right (under B), bonus (under the longer), both (across the boundary).
    int place = weighted_pick(rng, {2, 2, 2, 1});
    if (place == 2) place = d1 >= d2 ? 0 : 1;
    const BodyPartSet under = place == 0   ? texts[a].parts
                              : place == 1 ? texts[b].parts
                                           : (texts[a].parts | texts[b].parts);
    std::vector<double> wc(texts.size(), 0.0);
    bool any = false;
    for (size_t k = 0; k < texts.size(); ++k)
      if (static_cast<int>(k) != a && static_cast<int>(k) != b && (texts[k].parts & under) == 0) {
        wc[k] = w[k];
        any = true;
      }
    if (!any) continue;
    const int c = weighted_pick(rng, wc);
    double m = duration(), s = 0;
    const double total = d1 + d2;
    if (place == 0 || place == 1) {
      const double host_s = place == 0 ? 0.0 : d1, host_len = place == 0 ? d1 : d2;
      m = std::min(m, host_len);
      s = round2(host_s + rng.random() * (host_len - m));
    } else {
      m = std::min(m, total - 0.2);
      const double lo = std::max(0.0, d1 - m + 0.1), hi = std::min(d1 - 0.1, total - m);
      s = round2(lo + rng.random() * (hi - lo));
    }
    Timeline tl;
    tl.index = static_cast<int>(out.size());
    tl.intervals.push_back({texts[a].text, 0.0, d1, texts[a].parts, 0, 0, ""});
    tl.intervals.push_back({texts[b].text, d1, round2(total), texts[b].parts, 0, 0, ""});
    const double host_end = place == 0 ? d1 : round2(total);
    tl.intervals.push_back(
        {texts[c].text, s, std::min(round2(s + m), host_end), texts[c].parts, 1, 0, ""});
    out.push_back(std::move(tl));
  }
  return out;
}

int Benchmark::text_index(const std::string& text) const {
  for (size_t i = 0; i < texts.size(); ++i)
    if (texts[i].text.text == text) return static_cast<int>(i);
  return -1;
}

std::string golden_dir_for(const std::string& manifest_dir) {
  const char* env = std::getenv("STMC_GOLDEN_DIR");
  if (env != nullptr && *env != '\0') return env;
  // The checkout is the first folder above the manifest with include/stmc; the golden folder
  // sits beside it (../shared/golden), as for the tests.
  fs::path p = fs::absolute(manifest_dir.empty() ? "." : manifest_dir);
  for (; !p.empty(); p = p.parent_path()) {
    if (fs::exists(p / "include" / "stmc")) return (p.parent_path() / "shared" / "golden").string();
    if (p == p.parent_path()) break;
  }
  return (fs::absolute(manifest_dir) / ".." / ".." / ".." / "shared" / "golden").string();
}

Benchmark Benchmark::load(const std::string& path) {
  json doc;
  if (const auto bad = core::parse_json_input(core::read_file(path), doc))
    throw Error(ErrorCode::kFormat, path + ": not valid JSON: " + core::describe(*bad));
  if (doc.value("format", "") != "stmc-benchmark")
    throw_invalid(path +
                  ": not a benchmark manifest (field \"format\" must be "
                  "\"stmc-benchmark\"; write one with `stmc eval make-benchmark`)");
  Benchmark b;
  b.manifest_path = path;
  b.name = doc.value("name", fs::path(path).stem().string());
  b.dataset = doc.value("dataset", "");
  if (doc.contains("recipe")) b.recipe_json = doc.at("recipe").dump();
  if (!doc.contains("timelines") || !doc.at("timelines").is_string())
    throw_format(path + ": field \"timelines\" (a path) is missing");
  b.timelines = doc.at("timelines").get<std::string>();
  const std::string dir = fs::path(path).parent_path().string();
  if (b.timelines.rfind("golden:", 0) == 0)
    b.timelines_path = golden_dir_for(dir) + "/" + b.timelines.substr(7);
  else
    b.timelines_path = (fs::path(dir.empty() ? "." : dir) / b.timelines).string();
  auto read_texts = [&](const char* key, std::vector<TextCoverage>* dst) {
    int i = 0;
    for (const json& jt : doc.value(key, json::array())) {
      const std::string where = path + ": " + key + "[" + std::to_string(i++) + "]";
      TextCoverage c;
      c.text.text = jt.at("text").get<std::string>();
      c.text.parts = parts_from_json(jt.value("parts", json::array()), where);
      c.action_key = jt.value("action", "");
      c.caption_clips = jt.value("caption_clips", 0);
      for (const json& g : jt.value("ground_truth", json::array()))
        c.ground_truth.push_back(
            {g.at("clip").get<std::string>(), g.at("start").get<int>(), g.at("end").get<int>()});
      dst->push_back(std::move(c));
    }
  };
  read_texts("texts", &b.texts);
  read_texts("uncovered", &b.uncovered);
  if (b.texts.empty()) throw_format(path + ": no covered atomic texts (field \"texts\")");
  for (const auto& t : b.texts)
    if (t.ground_truth.empty())
      throw_format(path + ": text \"" + t.text.text + "\" has no ground_truth clips");
  return b;
}

std::string Benchmark::to_json() const {
  auto text_json = [](const TextCoverage& c) {
    json jt = {{"text", c.text.text},
               {"parts", parts_json(c.text.parts)},
               {"action", c.action_key},
               {"caption_clips", c.caption_clips}};
    if (!c.covered()) jt["reason"] = c.reason();
    json gt = json::array();
    for (const auto& g : c.ground_truth)
      gt.push_back({{"clip", g.clip}, {"start", g.start}, {"end", g.end}});
    jt["ground_truth"] = gt;
    return jt;
  };
  json doc = {{"format", "stmc-benchmark"}, {"version", 1},       {"name", name},
              {"timelines", timelines},     {"dataset", dataset}, {"fps", kDefaultFps}};
  if (!recipe_json.empty()) doc["recipe"] = json::parse(recipe_json);
  doc["texts"] = json::array();
  for (const auto& c : texts) doc["texts"].push_back(text_json(c));
  doc["uncovered"] = json::array();
  for (const auto& c : uncovered) doc["uncovered"].push_back(text_json(c));
  return doc.dump(1) + "\n";
}

void Benchmark::save(const std::string& path) const {
  core::write_file_atomic(path, to_json());
}

std::vector<Timeline> Benchmark::read_timelines() const {
  return read_timelines_file(timelines_path, TimelineFormat::kText);
}

const data::IndexedClip& ground_truth_clip(const data::ClipIndex& index, const GroundTruthClip& g,
                                           const std::string& where) {
  const int ci = index.find(g.clip);
  if (ci < 0)
    throw_invalid(where + ": ground-truth clip \"" + g.clip + "\" is not in " + index.dir +
                  "/index.json (was the benchmark made from another dataset?)");
  const data::IndexedClip& c = index.clips[ci];
  if (g.start < 0 || g.end > c.n_frames || g.start >= g.end)
    throw_invalid(where + ": ground-truth window of \"" + g.clip + "\" outside the clip");
  return c;
}

}  // namespace stmc::eval
