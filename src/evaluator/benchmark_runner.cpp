#include "evaluator/benchmark_runner.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/file_util.h"
#include "eval/benchmark.h"
#include "data/clip_index.h"
#include "eval/frechet_distance.h"
#include "eval/motion_metrics.h"
#include "evaluator/evaluator.h"
#include "io/safetensors.h"
#include "motion/smplrifke.h"
#include "stmc/error.h"

namespace stmc::evaluator {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kFidCrops = 5;
constexpr int kFidCropFrames = 100;  // 5 s at 20 fps
constexpr uint64_t kFidSeed = 20240115;

// What the metrics need of one motion: joints [T, 24, 3] and features [T, 205].
struct MotionData {
  int n_frames = 0;
  std::vector<double> joints;
  std::vector<float> feats;
};

MotionData from_motion(const Motion& m) {
  MotionData d;
  d.n_frames = m.n_frames;
  d.joints = m.joints;
  const std::vector<double> f = motion::smplrifke::encode(m);
  d.feats.assign(f.begin(), f.end());
  return d;
}

std::vector<float> window(const MotionData& d, int start, int end) {
  start = std::clamp(start, 0, d.n_frames - 1);
  end = std::clamp(end, start + 1, d.n_frames);
  return std::vector<float>(d.feats.begin() + static_cast<long>(start) * 205,
                            d.feats.begin() + static_cast<long>(end) * 205);
}

eval::JointsView view(const MotionData& d) {
  return {d.joints.data(), d.n_frames, 24};
}

// Accumulates the realism metrics over motions (means over points / motions).
struct RealismSums {
  double trans = 0, jerk = 0, skate = 0, sliding = 0, penetration = 0;
  int n_trans = 0, n_jerk = 0, n_skate = 0, n_motions = 0;
  void add(const MotionData& d, const std::vector<int>& points, double fps) {
    const eval::JointsView v = view(d);
    penetration += eval::floor_penetration(v).deepest_cm;  // the floor is z = 0
    ++n_motions;
    for (int p : points) {
      trans += eval::transition_distance_at(v, p);
      ++n_trans;
    }
    const double j = eval::seam_peak_jerk(v, points, fps);
    if (std::isfinite(j)) jerk += j * static_cast<double>(points.size()), n_jerk += points.size();
    const eval::FootSkating s = eval::foot_skating(v, fps);
    if (s.contact_pairs > 0) skate += s.speed_cm_s, sliding += s.sliding_ratio, ++n_skate;
  }
  void finish(MethodRow* r) const {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    r->trans_cm = n_trans ? trans / n_trans : nan;
    r->seam_jerk = n_jerk ? jerk / n_jerk : nan;
    r->skate_cm_s = n_skate ? skate / n_skate : nan;
    r->sliding_ratio = n_skate ? sliding / n_skate : nan;
    r->penetration_cm = n_motions ? penetration / n_motions : nan;
  }
};

std::string cache_signature(const BenchmarkRunOptions& o, const std::string& method) {
  json j = {{"model", fs::weakly_canonical(o.model).string()},
            {"model_bytes", static_cast<int64_t>(fs::file_size(o.model))},
            {"method", method},
            {"steps", o.steps},
            {"sampler", sampler_kind_name(*o.sampler)},
            {"overlap_s", o.overlap_s ? json(*o.overlap_s) : json(nullptr)},
            {"guidance", *o.guidance}};  // resolved by run_benchmark before any signature
  if (*o.sampler == SamplerKind::kHybrid) j["switch_t"] = *o.switch_t;
  return j.dump();
}

void save_cached(const std::string& path, const Motion& m, const std::string& signature,
                 double seconds) {
  io::SafeTensors st;
  st.set_metadata("stmc.eval.signature", signature);
  char secs[32];
  std::snprintf(secs, sizeof secs, "%.17g", seconds);  // round-trips exactly
  st.set_metadata("stmc.eval.seconds", secs);
  st.set_metadata("fps", std::to_string(m.fps));
  st.add("poses", io::TensorData::from_f64({m.n_frames, 22, 3}, m.poses));
  st.add("trans", io::TensorData::from_f64({m.n_frames, 3}, m.trans));
  st.add("joints", io::TensorData::from_f64({m.n_frames, 24, 3}, m.joints));
  st.save(path);  // atomic
}

// The cached motion, or nothing when absent or made with other settings.
std::optional<Motion> load_cached(const std::string& path, const std::string& signature,
                                  double* seconds) {
  if (!fs::exists(path)) return std::nullopt;
  const io::SafeTensors st = io::SafeTensors::load(path);
  const auto& md = st.metadata();
  const auto sig = md.find("stmc.eval.signature");
  if (sig == md.end() || sig->second != signature) return std::nullopt;
  Motion m;
  m.fps = std::stod(md.at("fps"));
  m.poses = st.get("poses").to_f64();
  m.trans = st.get("trans").to_f64();
  m.joints = st.get("joints").to_f64();
  m.n_frames = static_cast<int>(m.trans.size() / 3);
  m.validate();
  *seconds = std::stod(md.at("stmc.eval.seconds"));
  return m;
}

std::string fmt(double v, const char* f) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

json num(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

}  // namespace

std::string format_markdown(const std::vector<MethodRow>& rows, const std::string& title) {
  std::string s = "**" + title + "**\n\n";
  s += "| method | R@1 | R@3 | M2T | M2M | FID+ | Trans (cm) | Skate (cm/s) | Floor pen. (cm) "
       "| Seam jerk (m/s³) | timelines | s / timeline |\n";
  s += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodRow& r : rows) {
    s += "| " + r.method + " | " + fmt(r.semantic.r1, "%.1f") + " | " + fmt(r.semantic.r3, "%.1f") +
         " | " + fmt(r.semantic.m2t, "%.3f") + " | " + fmt(r.semantic.m2m, "%.3f") + " | " +
         fmt(r.fid, "%.3f") + " | " + fmt(r.trans_cm, "%.2f") + " | " + fmt(r.skate_cm_s, "%.1f") +
         " | " + fmt(r.penetration_cm, "%.2f") + " | " + fmt(r.seam_jerk, "%.0f") + " | " + std::to_string(r.timelines) + " | " +
         (r.method == "ground truth" ? std::string("–") : fmt(r.seconds_per_timeline, "%.2f")) +
         " |\n";
  }
  return s;
}

std::string results_stem(const BenchmarkRunOptions& o) {
  std::string stem = o.limit > 0 ? "results-limit" + std::to_string(o.limit) : "results";
  if (o.cleanup)
    stem += o.cleanup_options.feet ? "-cleanup" : "-skeleton";
  if (o.cleanup && o.cleanup_options.skeleton != SkeletonSource::kRotations)
    stem += "-" + skeleton_source_name(o.cleanup_options.skeleton);
  return stem;
}

BenchmarkRunResult run_benchmark(const BenchmarkRunOptions& options) {
  BenchmarkRunOptions o = options;  // with the guidance resolved once the model is loaded
  // Everything is validated before the first generation.
  const eval::Benchmark bench = eval::Benchmark::load(o.benchmark);
  std::vector<Timeline> timelines = bench.read_timelines();
  if (o.limit > 0 && static_cast<int>(timelines.size()) > o.limit) timelines.resize(o.limit);
  std::vector<GenerationMode> modes;
  for (const auto& m : o.methods) modes.push_back(parse_generation_mode(m));
  if (modes.empty()) throw_invalid("eval run: --methods names no method");
  const Evaluator evaluator = Evaluator::load(o.evaluator);
  Engine engine = Engine::load(o.model);
  if (!o.guidance) o.guidance = engine.default_guidance();
  if (!o.sampler) o.sampler = engine.default_sampler();
  if (!o.switch_t) o.switch_t = engine.default_switch_t();
  const data::ClipIndex index = data::ClipIndex::load(o.data_dir);
  const data::FeatureStore store = data::FeatureStore::load(o.data_dir);
  data::check_clip_rows(index, store, o.data_dir);
  const double fps = engine.fps();
  const int K = static_cast<int>(bench.texts.size());

  // Ground truth: windows of the test clips, per text.
  std::vector<std::vector<float>> gt_windows;
  std::vector<int> gt_label;
  std::vector<MotionData> gt_motion;
  std::map<std::string, int> unique_clip;  // clip window -> first gt index (for FID stats)
  std::vector<int> unique_gt;
  for (int k = 0; k < K; ++k)
    for (const auto& g : bench.texts[k].ground_truth) {
      const data::IndexedClip& c = eval::ground_truth_clip(index, g, o.benchmark);
      const float* f0 = store.row(c.offset + g.start);
      MotionData d;
      d.n_frames = g.end - g.start;
      d.feats.assign(f0, f0 + static_cast<size_t>(d.n_frames) * 205);
      const Motion m = motion::smplrifke::decode_motion(d.feats.data(), d.n_frames);
      d.joints = m.joints;
      const std::string key = g.clip + "@" + std::to_string(g.start);
      if (!unique_clip.count(key)) {
        unique_clip[key] = static_cast<int>(gt_windows.size());
        unique_gt.push_back(static_cast<int>(gt_windows.size()));
      }
      gt_windows.push_back(d.feats);
      gt_label.push_back(k);
      gt_motion.push_back(std::move(d));
    }
  std::vector<std::string> atomic;
  for (const auto& t : bench.texts) atomic.push_back(t.text.text);
  const eval::Embeddings text_emb = evaluator.embed_texts(atomic);
  const eval::Embeddings gt_emb = evaluator.embed_motions(gt_windows);
  const int E = evaluator.dim();
  std::vector<double> proto_sum(static_cast<size_t>(K) * E, 0.0);
  std::vector<int> proto_n(K, 0);
  for (size_t i = 0; i < gt_label.size(); ++i) {
    for (int d = 0; d < E; ++d) proto_sum[gt_label[i] * E + d] += gt_emb.row(i)[d];
    ++proto_n[gt_label[i]];
  }
  eval::Embeddings proto{E, proto_sum};
  proto = eval::l2_normalized(proto);
  eval::Embeddings gt_unique{E, {}};
  for (int i : unique_gt) gt_unique.append(gt_emb.row(i));
  const eval::GaussianStats gt_stats = eval::gaussian_stats(gt_unique.rows, E);

  std::vector<MethodRow> rows;
  {
    MethodRow gt;
    gt.method = "ground truth";
    // M2M against the prototype without the clip itself (the clip is its own perfect match).
    eval::Embeddings loo{E, {}};
    for (size_t i = 0; i < gt_label.size(); ++i) {
      std::vector<double> v(E);
      const int k = gt_label[i];
      for (int d = 0; d < E; ++d)
        v[d] = proto_n[k] > 1 ? proto_sum[k * E + d] - gt_emb.row(i)[d] : gt_emb.row(i)[d];
      loo.append(v.data());
    }
    gt.semantic = eval::semantic_scores(gt_emb, text_emb, proto, gt_label);
    double m2m = 0;
    for (size_t i = 0; i < gt_label.size(); ++i)
      m2m += (eval::cosine(gt_emb.row(i), loo.row(i), E) + 1) / 2;
    gt.semantic.m2m = gt_label.empty() ? 0 : m2m / gt_label.size();
    gt.fid = 0;  // by definition (spec §10)
    RealismSums rs;
    for (int i : unique_gt) rs.add(gt_motion[i], eval::quarter_points(gt_motion[i].n_frames), fps);
    rs.finish(&gt);
    gt.timelines = static_cast<int>(unique_gt.size());
    rows.push_back(gt);
  }

  const int total = static_cast<int>(timelines.size() * modes.size());
  int done = 0;
  // Per method: its table row and what the row is computed from.
  struct MethodAcc {
    MethodRow row;
    std::string dir, sig;
    eval::Embeddings crops, fid_crops;
    std::vector<int> labels;
    RealismSums rs;
    double seconds = 0;
  };
  std::vector<MethodAcc> acc;
  for (size_t mi = 0; mi < modes.size(); ++mi) {
    MethodAcc a{{}, o.out_dir + "/" + o.methods[mi], cache_signature(o, o.methods[mi]),
                eval::Embeddings{E, {}}, eval::Embeddings{E, {}}, {}, {}, 0};
    a.row.method = o.methods[mi];
    fs::create_directories(a.dir);
    acc.push_back(std::move(a));
  }
  // Timelines outer, methods inner: a drift in the machine's load hits every method alike, so
  // the seconds per timeline compare.
  for (size_t i = 0; i < timelines.size(); ++i) {
    const Timeline& tl = timelines[i];
    char name[32];
    std::snprintf(name, sizeof name, "%04zu", i);
    for (size_t mi = 0; mi < modes.size(); ++mi) {
      MethodAcc& a = acc[mi];
      if (o.progress) o.progress(done, total, a.row.method + " " + name);
      const std::string path = a.dir + "/" + name + ".safetensors";
      double secs = 0;
      std::optional<Motion> m = load_cached(path, a.sig, &secs);
      if (!m) {
        GenerateOptions g;
        g.mode = modes[mi];
        g.overlap_s = o.overlap_s;
        g.guidance = o.guidance;
        g.sampler = o.sampler;
        g.switch_t = o.switch_t;
        g.steps = o.steps;
        g.seed = i;
        g.cleanup = false;  // cached as decoded; cleaned below when asked for
        const auto t0 = std::chrono::steady_clock::now();
        m = engine.generate(tl, g);
        secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        save_cached(path, *m, a.sig, secs);
        ++a.row.generated;
      }
      a.seconds += secs;
      ++done;
      if (o.cleanup) clean_motion(*m, o.cleanup_options);
      const MotionData d = from_motion(*m);
      const std::vector<PlanText> texts = timeline_frame_texts(tl);
      std::vector<std::vector<float>> wins;
      std::vector<std::pair<int, int>> iv;
      for (const PlanText& t : texts) {
        iv.emplace_back(t.start, t.end);
        const int k = bench.text_index(t.text);
        if (k < 0) {
          ++a.row.uncovered_crops;
          continue;
        }
        wins.push_back(modes[mi] == GenerationMode::kOneText ? window(d, 0, d.n_frames)
                                                             : window(d, t.start, t.end));
        a.labels.push_back(k);
      }
      for (int s : eval::random_crop_starts(d.n_frames, kFidCropFrames, kFidCrops, kFidSeed + i))
        wins.push_back(window(d, s, s + kFidCropFrames));
      const eval::Embeddings e = evaluator.embed_motions(wins);
      const int n_sem = static_cast<int>(wins.size()) - kFidCrops;
      for (int w = 0; w < e.size(); ++w) (w < n_sem ? a.crops : a.fid_crops).append(e.row(w));
      const std::vector<int> points = modes[mi] == GenerationMode::kOneText
                                          ? eval::quarter_points(d.n_frames)
                                          : eval::interior_boundaries(iv, d.n_frames);
      a.rs.add(d, points, fps);
    }
  }
  for (MethodAcc& a : acc) {
    MethodRow& row = a.row;
    row.semantic = eval::semantic_scores(a.crops, text_emb, proto, a.labels);
    row.fid = a.fid_crops.size() >= 2
                  ? eval::frechet_distance(eval::gaussian_stats(a.fid_crops.rows, E), gt_stats)
                  : std::numeric_limits<double>::quiet_NaN();
    a.rs.finish(&row);
    row.timelines = static_cast<int>(timelines.size());
    row.seconds_per_timeline = timelines.empty() ? 0 : a.seconds / timelines.size();
    rows.push_back(row);
  }
  if (o.progress) o.progress(done, total, "done");

  BenchmarkRunResult res;
  res.rows = rows;
  std::string title = bench.name + " (" + std::to_string(timelines.size()) + " timelines, " +
                      std::to_string(K) + " atomic texts";
  if (!bench.uncovered.empty())
    title += "; " + std::to_string(bench.uncovered.size()) + " texts not covered";
  for (const MethodRow& r : rows)  // the generated methods share the crops: say how many count
    if (r.uncovered_crops > 0) {
      title += "; " + std::to_string(r.semantic.count) + " of " +
               std::to_string(r.semantic.count + r.uncovered_crops) +
               " crops per method have a covered text and are scored";
      break;
    }
  title += ")";
  res.markdown = format_markdown(rows, title);
  json jr = json::array();
  for (const MethodRow& r : rows)
    jr.push_back({{"method", r.method},
                  {"r1", num(r.semantic.r1)},
                  {"r3", num(r.semantic.r3)},
                  {"m2t", num(r.semantic.m2t)},
                  {"m2m", num(r.semantic.m2m)},
                  {"fid", num(r.fid)},
                  {"trans_cm", num(r.trans_cm)},
                  {"skate_cm_s", num(r.skate_cm_s)},
                  {"sliding_ratio", num(r.sliding_ratio)},
                  {"seam_jerk", num(r.seam_jerk)},
                  {"penetration_cm", num(r.penetration_cm)},
                  {"crops", r.semantic.count},
                  {"uncovered_crops", r.uncovered_crops},
                  {"timelines", r.timelines},
                  {"generated", r.generated},
                  {"seconds_per_timeline", num(r.seconds_per_timeline)}});
  json doc = {{"benchmark", bench.name},
              {"manifest", o.benchmark},
              {"model", o.model},
              {"evaluator", o.evaluator},
              {"steps", o.steps},
              {"sampler", sampler_kind_name(*o.sampler)},
              {"switch_t", *o.sampler == SamplerKind::kHybrid ? json(*o.switch_t) : json(nullptr)},
              {"overlap_s", o.overlap_s ? json(*o.overlap_s) : json(nullptr)},
              {"guidance", *o.guidance},
              {"limit", o.limit},
              {"cleanup", o.cleanup ? json{{"feet", o.cleanup_options.feet},
                                           {"skeleton", skeleton_source_name(
                                                            o.cleanup_options.skeleton)}}
                                    : json(nullptr)},
              {"atomic_texts", atomic},
              {"rows", jr}};
  res.json = doc.dump(1) + "\n";
  core::write_file_atomic(o.out_dir + "/" + results_stem(o) + ".json", res.json);
  core::write_file_atomic(o.out_dir + "/" + results_stem(o) + ".md", res.markdown);
  return res;
}

}  // namespace stmc::evaluator
