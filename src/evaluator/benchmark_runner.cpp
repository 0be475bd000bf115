#include "evaluator/benchmark_runner.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "core/file_util.h"
#include "data/clip_index.h"
#include "dist/group.h"
#include "eval/benchmark.h"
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

using motion::smplrifke::kNumFeats;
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
  return std::vector<float>(d.feats.begin() + static_cast<long>(start) * kNumFeats,
                            d.feats.begin() + static_cast<long>(end) * kNumFeats);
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
  // Only the non-reference context is named, so that earlier caches stay valid.
  if (*o.context != CropContext::kShared && method != "sinc" && method != "sinc-lerp")
    j["context"] = crop_context_name(*o.context);
  if (o.precision != Precision::kFp32) j["precision"] = precision_name(o.precision);  // likewise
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
         " | " + fmt(r.penetration_cm, "%.2f") + " | " + fmt(r.seam_jerk, "%.0f") + " | " +
         std::to_string(r.timelines) + " | " +
         (r.method == "ground truth" ? std::string("–") : fmt(r.seconds_per_timeline, "%.2f")) +
         " |\n";
  }
  return s;
}

std::string results_stem(const BenchmarkRunOptions& o) {
  std::string stem = o.limit > 0 ? "results-limit" + std::to_string(o.limit) : "results";
  if (o.cleanup) stem += o.cleanup_options.feet ? "-cleanup" : "-skeleton";
  if (o.cleanup && o.cleanup_options.skeleton != SkeletonSource::kRotations)
    stem += "-" + skeleton_source_name(o.cleanup_options.skeleton);
  return stem;
}

namespace {

// The benchmark's ground truth: a window of a test clip per (text, clip) pair, decoded.
struct GroundTruth {
  std::vector<std::vector<float>> windows;  // features [T, kNumFeats] per window
  std::vector<int> labels;                  // the text index of each window
  std::vector<MotionData> motions;          // per window
  std::vector<int> unique;                  // the first window of each distinct clip window
};

GroundTruth load_ground_truth(const eval::Benchmark& bench, const std::string& manifest,
                              const data::ClipIndex& index, const data::FeatureStore& store) {
  GroundTruth gt;
  std::set<std::string> seen;  // clip windows already listed (a clip may serve several texts)
  for (size_t k = 0; k < bench.texts.size(); ++k)
    for (const auto& g : bench.texts[k].ground_truth) {
      const data::IndexedClip& c = eval::ground_truth_clip(index, g, manifest);
      const float* f0 = store.row(c.offset + g.start);
      MotionData d;
      d.n_frames = g.end - g.start;
      d.feats.assign(f0, f0 + static_cast<size_t>(d.n_frames) * kNumFeats);
      d.joints = motion::smplrifke::decode_motion(d.feats.data(), d.n_frames).joints;
      if (seen.insert(g.clip + "@" + std::to_string(g.start)).second)
        gt.unique.push_back(static_cast<int>(gt.windows.size()));
      gt.windows.push_back(d.feats);
      gt.labels.push_back(static_cast<int>(k));
      gt.motions.push_back(std::move(d));
    }
  return gt;
}

// What every row is scored against, in the evaluator's embedding space.
struct Reference {
  int dim = 0;
  std::vector<std::string> texts;  // the atomic texts
  eval::Embeddings text_emb;       // per atomic text
  eval::Embeddings gt_emb;         // per ground-truth window
  std::vector<double> proto_sum;   // [texts, dim]: the sum of each text's window embeddings
  std::vector<int> proto_n;        // and their count
  eval::Embeddings proto;          // each text's normalized mean ground-truth embedding
  eval::GaussianStats gt_stats;    // of the distinct windows (FID)
};

Reference embed_reference(const Evaluator& evaluator, const eval::Benchmark& bench,
                          const GroundTruth& gt) {
  Reference r;
  for (const auto& t : bench.texts) r.texts.push_back(t.text.text);
  r.text_emb = evaluator.embed_texts(r.texts);
  r.gt_emb = evaluator.embed_motions(gt.windows);
  const int E = r.dim = evaluator.dim();
  const size_t K = bench.texts.size();
  r.proto_sum.assign(K * E, 0.0);
  r.proto_n.assign(K, 0);
  for (size_t i = 0; i < gt.labels.size(); ++i) {
    for (int d = 0; d < E; ++d) r.proto_sum[gt.labels[i] * E + d] += r.gt_emb.row(i)[d];
    ++r.proto_n[gt.labels[i]];
  }
  r.proto = eval::l2_normalized(eval::Embeddings{E, r.proto_sum});
  eval::Embeddings unique{E, {}};
  for (int i : gt.unique) unique.append(r.gt_emb.row(i));
  r.gt_stats = eval::gaussian_stats(unique.rows, E);
  return r;
}

// The first row: the test clips against their own texts. M2M compares each clip with its text's
// prototype without the clip itself (the clip is its own perfect match); FID is 0 by
// definition (spec §10).
MethodRow ground_truth_row(const GroundTruth& gt, const Reference& ref, double fps) {
  const int E = ref.dim;
  MethodRow row;
  row.method = "ground truth";
  eval::Embeddings loo{E, {}};
  for (size_t i = 0; i < gt.labels.size(); ++i) {
    std::vector<double> v(E);
    const int k = gt.labels[i];
    for (int d = 0; d < E; ++d)
      v[d] = ref.proto_n[k] > 1 ? ref.proto_sum[k * E + d] - ref.gt_emb.row(i)[d]
                                : ref.gt_emb.row(i)[d];
    loo.append(v.data());
  }
  row.semantic = eval::semantic_scores(ref.gt_emb, ref.text_emb, ref.proto, gt.labels);
  double m2m = 0;
  for (size_t i = 0; i < gt.labels.size(); ++i)
    m2m += (eval::cosine(ref.gt_emb.row(i), loo.row(i), E) + 1) / 2;
  row.semantic.m2m = gt.labels.empty() ? 0 : m2m / gt.labels.size();
  row.fid = 0;
  RealismSums rs;
  for (int i : gt.unique) rs.add(gt.motions[i], eval::quarter_points(gt.motions[i].n_frames), fps);
  rs.finish(&row);
  row.timelines = static_cast<int>(gt.unique.size());
  return row;
}

// One method of the run: its options, its cache, its table row and what the row is computed
// from.
struct MethodRun {
  GenerationMode mode = GenerationMode::kStmc;
  GenerateOptions options;  // the seed is the timeline's index
  std::string dir, signature;
  MethodRow row;
  eval::Embeddings crops, fid_crops;
  std::vector<int> labels;  // the text index of each crop
  RealismSums rs;
  double seconds = 0;
  int generated_elsewhere = 0;  // sharded: generated by the ranks before the scoring
};

// Every method's options, checked by the engine before the first generation.
std::vector<MethodRun> method_runs(const BenchmarkRunOptions& o, const Engine& engine, int E) {
  std::vector<MethodRun> runs;
  for (const std::string& name : o.methods) {
    MethodRun m;
    m.mode = parse_generation_mode(name);
    m.options.mode = m.mode;
    m.options.overlap_s = o.overlap_s;
    m.options.guidance = o.guidance;
    m.options.sampler = o.sampler;
    m.options.switch_t = o.switch_t;
    m.options.context = o.context;
    m.options.steps = o.steps;
    m.options.precision = o.precision;
    m.options.threads = o.threads;  // the engine splits them between libtorch and its forward
    m.options.cleanup = false;      // cached as decoded; cleaned when scored, when asked for
    engine.validate(m.options);
    m.dir = o.out_dir + "/" + name;
    m.signature = cache_signature(o, name);
    m.row.method = name;
    m.crops = eval::Embeddings{E, {}};
    m.fid_crops = eval::Embeddings{E, {}};
    runs.push_back(std::move(m));
  }
  return runs;
}

// Timeline i's name in the cache and in progress messages: its index, 4 digits.
std::string timeline_name(size_t i) {
  char name[32];
  std::snprintf(name, sizeof name, "%04zu", i);
  return name;
}

// Timelines [i0, i1) by method `m`: the cached motions where they were made with the same
// settings; the others generated now in one batch (each timeline with its own seed, its index)
// and cached. Adds the generation time to the method's: a batch's wall time is shared evenly.
std::vector<Motion> method_motions(Engine& engine, const std::vector<Timeline>& timelines,
                                   size_t i0, size_t i1, MethodRun& m) {
  std::vector<std::optional<Motion>> motions(i1 - i0);
  std::vector<std::string> paths(i1 - i0);
  std::vector<Timeline> todo;
  std::vector<size_t> todo_at;
  GenerateOptions g = m.options;
  for (size_t i = i0; i < i1; ++i) {
    paths[i - i0] = m.dir + "/" + timeline_name(i) + ".safetensors";
    double secs = 0;
    motions[i - i0] = load_cached(paths[i - i0], m.signature, &secs);
    if (motions[i - i0]) {
      m.seconds += secs;
      continue;
    }
    todo.push_back(timelines[i]);
    todo_at.push_back(i - i0);
    g.seeds.push_back(i);
  }
  if (!todo.empty()) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<Motion> made = engine.generate(todo, g);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
        static_cast<double>(made.size());
    for (size_t k = 0; k < made.size(); ++k) {
      save_cached(paths[todo_at[k]], made[k], m.signature, secs);
      m.seconds += secs;
      ++m.row.generated;
      motions[todo_at[k]] = std::move(made[k]);
    }
  }
  std::vector<Motion> out;
  for (auto& mo : motions) out.push_back(std::move(*mo));
  return out;
}

// The evaluator's embeddings of one motion's prompt crops (the whole motion for One Text) and
// its FID crops, and its realism at the prompt boundaries, into the method's sums.
void score_motion(const Evaluator& evaluator, const eval::Benchmark& bench, const Timeline& tl,
                  size_t i, const Motion& motion, double fps, MethodRun& m) {
  const MotionData d = from_motion(motion);
  const bool one_text = m.mode == GenerationMode::kOneText;
  std::vector<std::vector<float>> wins;
  std::vector<std::pair<int, int>> intervals;
  for (const PlanText& t : timeline_frame_texts(tl)) {
    intervals.emplace_back(t.start, t.end);
    const int k = bench.text_index(t.text);
    if (k < 0) {
      ++m.row.uncovered_crops;
      continue;
    }
    wins.push_back(one_text ? window(d, 0, d.n_frames) : window(d, t.start, t.end));
    m.labels.push_back(k);
  }
  for (int s : eval::random_crop_starts(d.n_frames, kFidCropFrames, kFidCrops, kFidSeed + i))
    wins.push_back(window(d, s, s + kFidCropFrames));
  const eval::Embeddings e = evaluator.embed_motions(wins);
  const int n_semantic = static_cast<int>(wins.size()) - kFidCrops;
  for (int w = 0; w < e.size(); ++w) (w < n_semantic ? m.crops : m.fid_crops).append(e.row(w));
  const std::vector<int> points = one_text ? eval::quarter_points(d.n_frames)
                                           : eval::interior_boundaries(intervals, d.n_frames);
  m.rs.add(d, points, fps);
}

MethodRow method_row(const MethodRun& m, const Reference& ref, size_t n_timelines) {
  MethodRow row = m.row;
  row.semantic = eval::semantic_scores(m.crops, ref.text_emb, ref.proto, m.labels);
  row.fid =
      m.fid_crops.size() >= 2
          ? eval::frechet_distance(eval::gaussian_stats(m.fid_crops.rows, ref.dim), ref.gt_stats)
          : std::numeric_limits<double>::quiet_NaN();
  m.rs.finish(&row);
  row.timelines = static_cast<int>(n_timelines);
  row.seconds_per_timeline = n_timelines == 0 ? 0 : m.seconds / n_timelines;
  return row;
}

// "NAME (N timelines, K atomic texts; ...)": the table's title.
std::string results_title(const eval::Benchmark& bench, size_t n_timelines,
                          const std::vector<MethodRow>& rows) {
  std::string title = bench.name + " (" + std::to_string(n_timelines) + " timelines, " +
                      std::to_string(bench.texts.size()) + " atomic texts";
  if (!bench.uncovered.empty())
    title += "; " + std::to_string(bench.uncovered.size()) + " texts not covered";
  for (const MethodRow& r : rows)  // the generated methods share the crops: say how many count
    if (r.uncovered_crops > 0) {
      title += "; " + std::to_string(r.semantic.count) + " of " +
               std::to_string(r.semantic.count + r.uncovered_crops) +
               " crops per method have a covered text and are scored";
      break;
    }
  return title + ")";
}

std::string results_json(const BenchmarkRunOptions& o, const eval::Benchmark& bench,
                         const std::vector<std::string>& atomic,
                         const std::vector<MethodRow>& rows) {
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
  const json cleanup = o.cleanup
                           ? json{{"feet", o.cleanup_options.feet},
                                  {"skeleton", skeleton_source_name(o.cleanup_options.skeleton)}}
                           : json(nullptr);
  const json doc = {
      {"benchmark", bench.name},
      {"manifest", o.benchmark},
      {"model", o.model},
      {"evaluator", o.evaluator},
      {"steps", o.steps},
      {"sampler", sampler_kind_name(*o.sampler)},
      {"switch_t", *o.sampler == SamplerKind::kHybrid ? json(*o.switch_t) : json(nullptr)},
      {"context", crop_context_name(*o.context)},
      {"overlap_s", o.overlap_s ? json(*o.overlap_s) : json(nullptr)},
      {"guidance", *o.guidance},
      {"limit", o.limit},
      {"cleanup", cleanup},
      {"atomic_texts", atomic},
      {"rows", jr}};
  return doc.dump(1) + "\n";
}

// The generation phase of a sharded run: every rank takes the next (timeline, method) job from
// the store's counter until none is left, and generates it into the cache (method_motion). The
// counts of generations are summed into each method's generated_elsewhere on every rank.
void generate_sharded(dist::Group& group, const BenchmarkRunOptions& o, Engine& engine,
                      const std::vector<Timeline>& timelines, std::vector<MethodRun>& runs) {
  // One cache for all: rank 0 leaves a file in it that every rank must see.
  std::string token;
  if (group.is_root()) {
    std::random_device rd;
    token = ".stmc-dist-check-" + std::to_string(rd()) + std::to_string(rd());
    core::write_file_atomic(o.out_dir + "/" + token, "");
  }
  group.broadcast_bytes(token, 0, "the cache folder check");
  std::vector<double> missing = {fs::exists(o.out_dir + "/" + token) ? 0.0 : group.rank() + 1.0};
  group.allreduce_max(missing, "the cache folder check");
  if (group.is_root()) fs::remove(o.out_dir + "/" + token);
  if (missing[0] > 0)
    throw_invalid("eval run --distributed: rank " +
                  std::to_string(static_cast<int>(missing[0]) - 1) +
                  " does not see rank 0's --out " + o.out_dir +
                  ": the cache must be one folder every rank shares");
  dist::SharedCounter jobs(group, "eval");
  // A job is one batch of timelines (o.batch of them) by one method.
  const size_t batch = static_cast<size_t>(o.batch);  // >= 1: run_benchmark checked it
  const size_t blocks = (timelines.size() + batch - 1) / batch;
  const int total = static_cast<int>(blocks * runs.size());
  std::vector<double> generated(runs.size(), 0.0);
  for (;;) {
    const int64_t j = jobs.next();
    if (j >= total) break;
    const size_t i0 = static_cast<size_t>(j) / runs.size() * batch;
    const size_t i1 = std::min(timelines.size(), i0 + batch);
    MethodRun& m = runs[static_cast<size_t>(j) % runs.size()];
    const std::string name = timeline_name(i0);
    if (o.progress) o.progress(static_cast<int>(j), total, m.row.method + " " + name);
    const int before = m.row.generated;
    method_motions(engine, timelines, i0, i1, m);
    generated[static_cast<size_t>(j) % runs.size()] += m.row.generated - before;
  }
  group.allreduce_sum(generated, "waiting for the other ranks' generations");
  for (size_t k = 0; k < runs.size(); ++k) {
    runs[k].generated_elsewhere = static_cast<int>(generated[k]);
    runs[k].row.generated = 0;
    runs[k].seconds = 0;
  }
}

}  // namespace

BenchmarkRunResult run_benchmark(const BenchmarkRunOptions& options) {
  BenchmarkRunOptions o = options;  // with the model's defaults filled in once it is loaded
  // Everything is read and checked before the first generation.
  const eval::Benchmark bench = eval::Benchmark::load(o.benchmark);
  std::vector<Timeline> timelines = bench.read_timelines();
  if (o.limit > 0 && static_cast<int>(timelines.size()) > o.limit) timelines.resize(o.limit);
  for (const auto& m : o.methods) parse_generation_mode(m);
  if (o.methods.empty()) throw_invalid("eval run: --methods names no method");
  if (o.batch < 1)
    throw OptionError("batch", "must be at least 1 (got " + std::to_string(o.batch) + ")");
  const Evaluator evaluator = Evaluator::load(o.evaluator);
  Engine engine = Engine::load(o.model);
  if (!o.guidance) o.guidance = engine.default_guidance();
  if (!o.sampler) o.sampler = engine.default_sampler();
  if (!o.switch_t) o.switch_t = engine.default_switch_t();
  if (!o.context) o.context = engine.default_context();
  const data::ClipIndex index = data::ClipIndex::load(o.data_dir);
  const data::FeatureStore store = data::FeatureStore::load(o.data_dir);
  data::check_clip_rows(index, store, o.data_dir);
  const double fps = engine.fps();
  std::vector<MethodRun> runs = method_runs(o, engine, evaluator.dim());

  for (const MethodRun& m : runs) fs::create_directories(m.dir);
  const int total = static_cast<int>(timelines.size() * runs.size());
  if (o.group && !o.group->is_root()) {  // generations only; rank 0 checks and scores
    generate_sharded(*o.group, o, engine, timelines, runs);
    return {};
  }
  const GroundTruth gt = load_ground_truth(bench, o.benchmark, index, store);
  const Reference ref = embed_reference(evaluator, bench, gt);
  std::vector<MethodRow> rows = {ground_truth_row(gt, ref, fps)};
  if (o.group) generate_sharded(*o.group, o, engine, timelines, runs);
  int done = 0;
  // Timelines outer, methods inner: a drift in the machine's load hits every method alike, so
  // the seconds per timeline compare.
  const size_t batch = static_cast<size_t>(o.batch);  // >= 1, checked above
  for (size_t i0 = 0; i0 < timelines.size(); i0 += batch) {
    const size_t i1 = std::min(timelines.size(), i0 + batch);
    const std::string name = timeline_name(i0);
    for (MethodRun& m : runs) {
      if (o.progress) o.progress(done, total, m.row.method + " " + name);
      std::vector<Motion> motions = method_motions(engine, timelines, i0, i1, m);
      for (size_t i = i0; i < i1; ++i) {
        Motion& motion = motions[i - i0];
        ++done;
        if (o.cleanup) clean_motion(motion, o.cleanup_options);
        score_motion(evaluator, bench, timelines[i], i, motion, fps, m);
      }
    }
  }
  for (MethodRun& m : runs) {
    m.row.generated += m.generated_elsewhere;
    rows.push_back(method_row(m, ref, timelines.size()));
  }
  if (o.progress) o.progress(done, total, "done");

  BenchmarkRunResult res;
  res.rows = rows;
  res.markdown = format_markdown(rows, results_title(bench, timelines.size(), rows));
  res.json = results_json(o, bench, ref.texts, rows);
  core::write_file_atomic(o.out_dir + "/" + results_stem(o) + ".json", res.json);
  core::write_file_atomic(o.out_dir + "/" + results_stem(o) + ".md", res.markdown);
  return res;
}

}  // namespace stmc::evaluator
