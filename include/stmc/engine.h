// The generation engine: a model file in, Motions out, for any timeline and any of the paper's
// methods (spec §3). No torch types here (pimpl), so programs and the server include it freely.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stmc/cleanup.h"
#include "stmc/error.h"
#include "stmc/motion.h"
#include "stmc/plan.h"
#include "stmc/timeline.h"

namespace stmc {

enum class GenerationMode { kStmc, kSinc, kSincLerp, kOneText, kSingleTrack };
// kDdpm: the reference's DDPM, whose noise scale is the posterior *variance* β̃_t (spec §4);
// kDdpmTextbook: DDPM with σ_t = sqrt(β̃_t) (Ho et al. 2020); kDdim: DDIM (η = 0), any steps;
// kHybrid: DDIM (η = 0) steps while t >= the switch step, then the reference's DDPM (all T
// steps; docs/results.md, issue 18: early deterministic steps keep an arm prompt's pose that
// DDPM's early re-noising lets the walking legs overrule).
enum class SamplerKind { kDdpm, kDdim, kDdpmTextbook, kHybrid };
// The samplers that run all T steps of the model (every one but DDIM).
inline bool is_ddpm(SamplerKind k) {
  return k != SamplerKind::kDdim;
}

// What each prompt's crop sees of the body parts it does not drive, in the STMC modes
// (docs/composition.md). kShared: the composed timeline, as the reference; a crop sees the
// other prompts' body parts and adapts to them. kOwn: a state of its own, denoised with its own
// predictions as SINC does, so that an arm prompt over a leg prompt keeps the arm action the
// model knows for its text; the parts it drives stay shared, and transitions are stitched as
// with kShared. The SINC modes always use their own crops.
enum class CropContext { kShared, kOwn };

// A generation option rejected with a reason. `field` names the option as the HTTP API does
// ("mode", "overlap", "guidance", "sampler", "switch_t", "steps"; the CLI's flag is the same
// with '-' for '_'), `reason` says what is wrong with it ("60 is not in [0, 50]"), and what() is
// "field: reason". Each caller puts its own name for the option before the same reason:
// `stmc generate` says "--switch-t: ...", the server "options.switch_t: ...".
class OptionError : public Error {
 public:
  OptionError(const std::string& field, const std::string& reason)
      : Error(ErrorCode::kInvalidInput, field + ": " + reason), field_(field), reason_(reason) {}
  const std::string& field() const { return field_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string field_;
  std::string reason_;
};

// The largest classifier-free guidance weight a request or a model file may ask for.
inline constexpr double kMaxGuidance = 50.0;
// The longest blend margin inside an edit window (GenerateOptions::edit_margin_s), seconds.
inline constexpr double kMaxEditMarginSeconds = 10.0;

// "stmc", "sinc", "sinc-lerp" (or "sinc_lerp"), "onetext", "singletrack"; "ddpm", "ddim",
// "ddpm-textbook", "hybrid"; "shared", "own". Throw OptionError ("mode" / "sampler" / "context")
// listing the accepted names.
GenerationMode parse_generation_mode(const std::string& name);
SamplerKind parse_sampler_kind(const std::string& name);
std::string sampler_kind_name(SamplerKind kind);  // the name parse_sampler_kind reads
CropContext parse_crop_context(const std::string& name);
std::string crop_context_name(CropContext context);
enum class WaypointMethod { kProjection, kGradient, kReconstruction };
// "projection", "gradient", "reconstruction" (GenerateOptions::waypoint_method); throws
// OptionError ("waypoint_method").
WaypointMethod parse_waypoint_method(const std::string& name);
// The arithmetic of the denoiser's Linear layers (GenerateOptions::precision). kFp32: float32
// throughout (the reference's numbers, the default). kBf16: the transformer layers' GEMMs (QKV,
// out-projection, feed-forward) take bfloat16 inputs and weights with float32 accumulation
// (oneDNN through libtorch); the residual stream, layer norms, attention and the embeddings
// stay float32. Only on a CPU with AVX512-BF16 or AMX-BF16: elsewhere validate_generate_options
// refuses kBf16 ("precision"). docs/performance.md measures it.
enum class Precision { kFp32, kBf16 };
// "fp32", "bf16"; throws OptionError ("precision") listing them.
Precision parse_precision(const std::string& name);
std::string precision_name(Precision precision);

// Diagnostics: one denoiser prediction at diffusion step t (T−1 first), unnormalized features
// [n_frames, n_features] row-major. `crop` indexes the timeline's plan crops (all_intervals: the
// texts, then the transitions), or is -1 for STMC's combined timeline (start 0, max_t frames).
struct CropPrediction {
  int t = 0;
  int timeline = 0;
  int crop = 0;
  std::string text;
  int start = 0;
  int n_frames = 0;
  int n_features = 0;
  const float* x0 = nullptr;
};

// A time range of the timeline to regenerate (seconds, like the intervals), [start, end).
struct EditWindow {
  double start = 0.0;
  double end = 0.0;
};

// "2.5-4.0,6-7" (seconds) and/or "track:interval" (0-based: that interval's time range), comma
// separated. Throws OptionError(`field`, naming the bad item).
std::vector<EditWindow> parse_edit_windows(const std::string& spec, const Timeline& timeline,
                                           const std::string& field = "regenerate");

struct GenerateOptions;

// An edit's regenerated frame spans (sorted, merged; frames beyond the base's end included) for
// a timeline of `max_t` frames at `fps`, after the request's edit rules: the base motion is
// valid, at `fps`, at least 2 and at most max_t frames long; every window is inside the
// timeline; something is regenerated. Empty without an edit base. Throws OptionError ("edit",
// "regenerate"). plan_generation checks them, so a server refuses a bad edit when submitted.
std::vector<FrameSpan> edit_spans(const GenerateOptions& options, const Timeline& timeline,
                                  int max_t, double fps);

// A timeline's constraints (docs/editing.md) against its plan of `max_t` frames at `fps` and an
// edit's `spans` (edit_spans): keyframe and waypoint times inside the timeline (and inside the
// regenerated windows of an edit), one keyframe per frame, each with a pose, waypoints in time
// order and at most kMaxWaypointSpeed apart (the first from the start: the edit base's first
// pelvis position, else the origin); loops and waypoints need an STMC-family mode.
// Error(kInvalidInput) naming the constraint. plan_generation checks them; reading a keyframe's
// motion file is left to the engine.
void check_constraints(const Timeline& timeline, int max_t, double fps,
                       const GenerateOptions& options, const std::vector<FrameSpan>& spans);

struct GenerateOptions {
  GenerationMode mode = GenerationMode::kStmc;
  std::optional<double> overlap_s;  // unset: the timeline's own (JSON), else 0.5 s
  std::optional<double> guidance;   // CFG weight w; unset: the model's (Engine::default_guidance)
  std::optional<SamplerKind> sampler;  // unset: the model's (Engine::default_sampler)
  // kHybrid: DDIM for t >= switch_t, DDPM below; unset: the model's (Engine::default_switch_t).
  std::optional<int> switch_t;
  std::optional<CropContext> context;  // unset: the model's (Engine::default_context)
  int steps = 0;                       // 0: the model's T; DDPM and hybrid need exactly T
  uint64_t seed = 0;                   // noise and SINC tie-breaks; same seed, same motion
  // A batch (several timelines in one call, sampled in the same denoiser forwards): one seed per
  // timeline, each timeline's noise and tie-breaks from its own, so that it gets the motion it
  // gets alone with that seed, up to the float rounding of the larger products (joints within
  // 1e-4 m; tests/torch/batch_generation_test.cpp), in every mode and context. Waypoints'
  // reconstruction guidance takes one step for the whole batch, so only there do timelines of a
  // batch affect each other. Empty: `seed` drives the whole batch as one stream, as the
  // reference's batch does.
  std::vector<uint64_t> seeds;
  int threads = 0;               // intra-op threads; 0 keeps the current setting
  bool reference_noise = false;  // the golden Irwin–Hall generator (conformance) instead of N(0,1)
  Precision precision = Precision::kFp32;  // the denoiser's GEMMs (see Precision)
  std::function<void(int step, int total)> progress;
  const std::atomic<bool>* cancel = nullptr;  // set it to stop: Error(kCancelled)
  // Called at every step for every crop (and the combine) when set; slows sampling down.
  std::function<void(const CropPrediction&)> on_prediction;
  // After sampling: one skeleton and held foot contacts (stmc/cleanup.h, docs/cleanup.md).
  // false returns the motion as decoded from the features, as the reference does.
  bool cleanup = true;
  CleanupOptions cleanup_options;

  // Editing (docs/editing.md), one timeline only: the base motion (a result of stmc at the
  // model's fps) is kept outside `regenerate`, exactly (poses, trans, joints); inside, the
  // frames are generated in agreement with it (inpainting at every step, the base noised to
  // the step outside the windows). Frames beyond the base's end are regenerated too.
  std::shared_ptr<const Motion> edit_base;
  std::vector<EditWindow> regenerate;
  double edit_margin_s = 0.5;  // inside each window: the base's hold ramps from 1 to 0
  // Root waypoints (Timeline::waypoints), applied to the predicted x0 at every denoising step:
  // kProjection puts the decoded root on the waypoints exactly (closed form); kGradient takes
  // `waypoint_steps` gradient steps on the waypoint loss through the differentiable root
  // decoder (libtorch autograd); kReconstruction (default) is the projection and, before each
  // denoiser pass, a step of the state along the waypoint loss's gradient taken through the
  // denoiser (the model then paces the legs to the path: less foot skating, ~2.5x the time);
  // `waypoint_strength` of the loss removed per step to first order. docs/editing.md
  // compares them.
  WaypointMethod waypoint_method = WaypointMethod::kReconstruction;
  int waypoint_steps = 8;
  double waypoint_strength = 1.0;
  // The clean-up's CleanupOptions::max_hold_shift (at least) for a motion with user waypoints:
  // the waypoints move the pelvis away from where the model's legs put it, so a planted foot
  // must be held through a larger shift than a free motion needs (0.15 m against 0.08: foot
  // skating with waypoints 1.06x that without over 96 cases, against 1.21x; docs/editing.md).
  // An edit's window ends alone (anchors) keep cleanup_options' value. 0..0.5 m.
  double waypoint_hold_shift = 0.15;
  // Pose keyframes (Timeline::keyframes): the pose is imputed at its frame and, fading out,
  // over this long on each side (so the motion leads into it); exact at the frame itself.
  double keyframe_spread_s = 0.5;
  // Loops (Timeline::loop): the wrap crop's frames on each side of the seam.
  double loop_seconds = 1.0;
};

// What editing and the constraints did (docs/editing.md).
struct ConstraintReport {
  std::vector<FrameSpan> regenerated;  // frame spans regenerated (merged, sorted)
  // Per regenerated span that ends before the motion: how far the span's own root path missed
  // the base's next frame (spread over the span's velocities; motion/motion_edit.h).
  std::vector<double> closure_m, closure_heading_rad;
  // Per keyframe: the largest distance (m) of a constrained joint from the pose, root-relative
  // in the heading frame, before the clean-up; per waypoint: the pelvis' distance (m).
  std::vector<double> keyframe_error_m, waypoint_error_m;
};

// What a model allows a request and what it assumes when an option is unset: all that checking
// and planning a request needs (validate_generate_options, plan_generation). Engine::limits()
// gives the loaded model's; the server keeps a copy for its request threads, because its worker
// thread owns the Engine.
struct GenerationLimits {
  int timesteps = 0;  // T: DDPM and hybrid run all of them; DDIM at most that many
  SamplerKind default_sampler = SamplerKind::kDdpm;    // for an unset GenerateOptions::sampler
  int default_switch_t = 0;                            // for an unset switch_t (hybrid)
  double default_guidance = 2.5;                       // for an unset guidance
  CropContext default_context = CropContext::kShared;  // for an unset context
  // Motion frames one crop can hold (the positional table less the time, text and register
  // tokens); 0: no bound but kMaxTextSeconds. Bounds the pieces of long texts.
  int crop_capacity = 0;
  double fps = kDefaultFps;
};

// Checks every option against a model's limits before any work: overlap in
// [0, kMaxOverlapSeconds], guidance in [0, kMaxGuidance], switch_t in 1..T-1, steps in 0..T, and
// exactly T steps (or 0) for the samplers that run every step, and bf16 precision only on a CPU
// with bf16 instructions (core/cpu_features.h). Throws OptionError.
void validate_generate_options(const GenerateOptions& options, const GenerationLimits& limits);
// The denoising steps a valid request runs: T for the DDPM samplers, else steps (0: T).
int generation_steps(const GenerateOptions& options, const GenerationLimits& limits);
// The plans a request samples, one per timeline: validate_generate_options, then each timeline
// validated as written (messages name its intervals), turned into the mode's timeline (onetext,
// singletrack) and planned with the mode's plan options (SINC: no extension, no transitions),
// the overlap (the options', else the timeline's, else 0.5 s), long texts cut into pieces that
// fit `limits.crop_capacity`, and ties broken by Python's stream seeded with options.seed (one
// stream across the timelines). Error(kInvalidInput) for a timeline that cannot be planned.
// `enumerate_alternatives`: also list every outcome of the tie sites (Plan::alternatives).
std::vector<Plan> plan_generation(const std::vector<Timeline>& timelines,
                                  const GenerateOptions& options, const GenerationLimits& limits,
                                  bool enumerate_alternatives = false);

struct GenerateStats {
  int steps = 0;
  int forwards_per_step = 0;
  double padding_waste = 0;  // padded frames / frames processed by the denoiser
  double wall_s = 0;
  std::vector<CleanupReport> cleanup;         // one per motion when GenerateOptions::cleanup is set
  std::vector<ConstraintReport> constraints;  // one per motion
};

class Engine {
 public:
  // Loads and validates a model file (docs/model-format.md). `text_table`: an embeddings table
  // to use instead of (or when the model has no) embedded table.
  static Engine load(const std::string& model_path, const std::string& text_table = "");
  Engine(Engine&&) noexcept;
  Engine& operator=(Engine&&) noexcept;
  ~Engine();

  double fps() const;
  // Notes on the texts of `timeline` for the user: words the model's vocabulary lacks and
  // words beyond its token limit (GloVe-word models), BPE tokens beyond CLIP's context (CLIP
  // models); empty for table models and clean texts.
  std::vector<std::string> text_warnings(const Timeline& timeline) const;
  int timesteps() const;
  // The CFG weight generate() uses when GenerateOptions::guidance is unset: the model file's
  // "sampling" metadata (docs/model-format.md), else the reference's 2.5.
  double default_guidance() const;
  // The sampler generate() uses when GenerateOptions::sampler is unset: the model file's
  // "sampling" metadata, else the reference's DDPM; and the hybrid sampler's switch step when
  // GenerateOptions::switch_t is unset: the file's, else T / 2.
  SamplerKind default_sampler() const;
  int default_switch_t() const;
  // The crop context generate() uses when GenerateOptions::context is unset: the model file's
  // "sampling" metadata, else kShared (the reference).
  CropContext default_context() const;
  // Motion frames one crop can hold: the positional table less the time, text and register
  // tokens. generate() cuts text intervals longer than kMaxTextSeconds (or than this, less the
  // overlap) into overlapping pieces of the same text (PlanOptions::max_text_frames).
  int crop_capacity() const;
  // All of the above that checking and planning a request needs.
  GenerationLimits limits() const;

  // validate_generate_options with this model's limits: throws OptionError.
  void validate(const GenerateOptions& options) const;
  // plan_generation with this model's limits: what generate() samples.
  std::vector<Plan> plan(const std::vector<Timeline>& timelines,
                         const GenerateOptions& options) const;
  Plan plan(const Timeline& timeline, const GenerateOptions& options) const;

  // All timelines in one batch (padded to the longest), one Motion each: sample(plan(...)).
  // Everything (timelines, options, texts) is validated before the first denoiser call.
  std::vector<Motion> generate(const std::vector<Timeline>& timelines,
                               const GenerateOptions& options, GenerateStats* stats = nullptr);
  Motion generate(const Timeline& timeline, const GenerateOptions& options,
                  GenerateStats* stats = nullptr);
  // Samples plans that plan() made with the same options (mode, overlap, seed), for a caller
  // that plans ahead, as the server does when a job is submitted. The options are validated
  // again; a plan of another mode is rejected.
  std::vector<Motion> sample(const std::vector<Plan>& plans, const GenerateOptions& options,
                             GenerateStats* stats = nullptr);
  Motion sample(const Plan& plan, const GenerateOptions& options, GenerateStats* stats = nullptr);

 private:
  struct Impl;
  explicit Engine(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace stmc
