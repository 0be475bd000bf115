#include "evaluator/prompt_scores.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "data/clip_index.h"
#include "evaluator/evaluator.h"
#include "io/safetensors.h"
#include "motion/smplrifke.h"
#include "stmc/error.h"
#include "stmc/shipped_models.h"

namespace stmc::evaluator {

namespace {

std::string file_name(const std::string& p) {
  return std::filesystem::path(p).filename().string();
}

}  // namespace

int write_calibration(const std::string& data_dir, const std::string& evaluator_path,
                      const std::string& out_path) {
  const Evaluator ev = Evaluator::load(evaluator_path);
  const data::ClipIndex index = data::ClipIndex::load(data_dir);
  const data::FeatureStore store = data::FeatureStore::load(data_dir);
  data::check_clip_rows(index, store, data_dir);
  std::vector<std::vector<float>> windows;
  std::vector<std::string> texts;
  std::vector<int> clip_of;
  for (const data::IndexedClip& c : index.clips) {
    if (c.split != "test" || c.reversed || c.multi_action || c.n_frames < 1 || c.captions.empty())
      continue;
    const float* f0 = store.row(c.offset);
    windows.emplace_back(f0, f0 + static_cast<size_t>(c.n_frames) * motion::smplrifke::kNumFeats);
    for (const data::ClipCaption& cap : c.captions) {
      texts.push_back(cap.text);
      clip_of.push_back(static_cast<int>(windows.size()) - 1);
    }
  }
  if (texts.empty()) throw_invalid(data_dir + ": no test clips with captions to calibrate on");
  const eval::Embeddings m = ev.embed_motions(windows);
  const eval::Embeddings t = ev.embed_texts(texts);
  const int E = ev.dim();
  std::vector<float> emb, scores;
  for (size_t i = 0; i < texts.size(); ++i) {
    scores.push_back(static_cast<float>(eval::cosine(t.row(i), m.row(clip_of[i]), E)));
    for (int d = 0; d < E; ++d) emb.push_back(static_cast<float>(t.row(i)[d]));
  }
  io::SafeTensors st;
  st.add("text_embeddings", io::TensorData::from_f32({static_cast<int64_t>(texts.size()), E}, emb));
  st.add("scores", io::TensorData::from_f32({static_cast<int64_t>(texts.size())}, scores));
  st.set_metadata("stmc.kind", kCalibrationKind);
  st.set_metadata("stmc.calibration",
                  nlohmann::json{{"evaluator", file_name(evaluator_path)},
                                 {"evaluator_bytes", std::filesystem::file_size(evaluator_path)},
                                 {"clips", windows.size()},
                                 {"texts", texts}}
                      .dump());
  core::write_file_atomic(out_path, st.serialize());
  return static_cast<int>(texts.size());
}

struct PromptScorer::Impl {
  Evaluator evaluator;
  int dim = 0;
  std::vector<float> embeddings;  // [N, dim], unit rows
  std::vector<float> scores;      // [N]
};

PromptScorer::PromptScorer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PromptScorer::PromptScorer(PromptScorer&&) noexcept = default;
PromptScorer& PromptScorer::operator=(PromptScorer&&) noexcept = default;
PromptScorer::~PromptScorer() = default;

PromptScorer PromptScorer::load(const std::string& evaluator_path,
                                const std::string& calibration_path) {
  Evaluator ev = Evaluator::load(evaluator_path);
  const io::SafeTensors st = io::SafeTensors::load(calibration_path);
  const auto kind = st.metadata().find("stmc.kind");
  if (kind == st.metadata().end() || kind->second != kCalibrationKind)
    throw_invalid(calibration_path + ": not an evaluator calibration (metadata stmc.kind is not '" +
                  std::string(kCalibrationKind) + "')");
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(st.metadata().at("stmc.calibration"));
  } catch (const std::exception&) {
    throw_invalid(calibration_path + ": metadata stmc.calibration is missing or not JSON");
  }
  const auto bytes = std::filesystem::file_size(evaluator_path);
  if (!meta.contains("evaluator_bytes") || !meta["evaluator_bytes"].is_number_unsigned() ||
      meta["evaluator_bytes"].get<uint64_t>() != bytes)
    throw_invalid(calibration_path + ": made for another evaluator than " + evaluator_path +
                  " (remake it with `stmc eval calibrate`)");
  auto impl = std::make_unique<Impl>(Impl{std::move(ev), 0, {}, {}});
  impl->dim = impl->evaluator.dim();
  const io::TensorData& e = st.get("text_embeddings");
  const io::TensorData& s = st.get("scores");
  if (e.shape.size() != 2 || e.shape[1] != impl->dim || s.shape.size() != 1 ||
      s.shape[0] != e.shape[0] || e.shape[0] < 1)
    throw_invalid(calibration_path + ": text_embeddings must be [N, " + std::to_string(impl->dim) +
                  "] and scores [N], N >= 1");
  impl->embeddings = e.to_f32();
  impl->scores = s.to_f32();
  for (float v : impl->scores)
    if (!std::isfinite(v)) throw_invalid(calibration_path + ": scores: a value is not finite");
  return PromptScorer(std::move(impl));
}

void PromptScorer::score(const Motion& m, const Timeline& tl, eval::MotionDiagnostics& d) const {
  const std::vector<PlanText> texts = timeline_frame_texts(tl);
  if (texts.empty() || m.n_frames < 1) return;
  const std::vector<double> f = motion::smplrifke::encode(m);
  // A prompt longer than kMaxScoredFrames (the evaluator's clips are at most 10 s) is scored
  // as the mean over consecutive windows of at most that length.
  std::vector<std::vector<float>> windows;
  std::vector<int> first_window(texts.size() + 1, 0);
  std::vector<std::string> prompt_texts;
  for (size_t i = 0; i < texts.size(); ++i) {
    const int a = std::clamp(texts[i].start, 0, m.n_frames - 1);
    const int b = std::clamp(texts[i].end, a + 1, m.n_frames);
    const int pieces = (b - a + kMaxScoredFrames - 1) / kMaxScoredFrames;
    for (int k = 0; k < pieces; ++k) {
      const int wa = a + static_cast<int>(static_cast<int64_t>(b - a) * k / pieces);
      const int wb = a + static_cast<int>(static_cast<int64_t>(b - a) * (k + 1) / pieces);
      windows.emplace_back(f.begin() + static_cast<long>(wa) * motion::smplrifke::kNumFeats,
                           f.begin() + static_cast<long>(wb) * motion::smplrifke::kNumFeats);
    }
    first_window[i + 1] = static_cast<int>(windows.size());
    prompt_texts.push_back(texts[i].text);
  }
  const Impl& im = *impl_;
  const eval::Embeddings me = im.evaluator.embed_motions(windows);
  const eval::Embeddings te = im.evaluator.embed_texts(prompt_texts);
  const int n_ref = static_cast<int>(im.scores.size());
  for (size_t i = 0; i < texts.size() && i < d.prompts.size(); ++i) {
    double score = 0;
    for (int w = first_window[i]; w < first_window[i + 1]; ++w)
      score += eval::cosine(te.row(i), me.row(w), im.dim);
    score /= std::max(1, first_window[i + 1] - first_window[i]);
    // The most similar calibration captions (cosine of the text embeddings).
    std::vector<std::pair<double, int>> sim(n_ref);
    for (int r = 0; r < n_ref; ++r) {
      double c = 0;
      for (int k = 0; k < im.dim; ++k)
        c += te.row(i)[k] * im.embeddings[static_cast<size_t>(r) * im.dim + k];
      sim[r] = {c, r};
    }
    const int k = std::min(kReferenceClips, n_ref);
    std::partial_sort(sim.begin(), sim.begin() + k, sim.end(),
                      [](const auto& a, const auto& b) { return a.first > b.first; });
    int below = 0;
    for (int r = 0; r < k; ++r) below += im.scores[sim[r].second] < score ? 1 : 0;
    d.prompts[i].score = score;
    d.prompts[i].percentile = 100.0 * below / k;
    d.prompts[i].reference_clips = k;
  }
}

std::string default_calibration_path() {
  try {
    return find_shipped_model(kShippedCalibration, "STMC_CALIBRATION",
                              "make one with `stmc eval calibrate --data DIR -o FILE`");
  } catch (const Error&) {
    return "";
  }
}

std::optional<PromptScorer> load_shipped_prompt_scorer(std::string* problem) {
  if (problem != nullptr) problem->clear();
  const std::string cal = default_calibration_path();
  if (cal.empty()) return std::nullopt;
  try {
    return PromptScorer::load(default_evaluator_model(), cal);
  } catch (const std::exception& e) {
    if (problem != nullptr) *problem = e.what();
    return std::nullopt;
  }
}

}  // namespace stmc::evaluator
