// Shared by the commands that load the generator (generate, render, serve): the model-file
// options, and the sampling options of generate and render, registered once with one help text.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <string>

#include "stmc/engine.h"

namespace stmc::app {

struct ModelCliOptions {
  std::string model;  // empty: the shipped generator (or $STMC_MODEL)
  std::string text_table;
  std::string bodyparts_model;  // empty: the shipped body-part predictor
};

inline void add_model_options(CLI::App* sub, ModelCliOptions& o) {
  sub->add_option(
      "--model", o.model,
      "Model file (default: the shipped models/stmc-small.safetensors, or $STMC_MODEL)");
  sub->add_option("--text-table", o.text_table,
                  "Text-embedding table to use instead of the model's embedded one");
  sub->add_option("--bodyparts-model", o.bodyparts_model,
                  "Body-part predictor for intervals that name no parts (default: the "
                  "shipped models/bodyparts.safetensors)");
}

// The values of the sampling flags are checked by the engine (validate_generate_options) once the
// model is loaded, with the same reasons as the HTTP API's; main() puts the flag before them.

// --guidance W into `out` (left unset when not given: the model's own weight is used).
inline void add_guidance_option(CLI::App* sub, std::optional<double>& out) {
  sub->add_option("--guidance", out,
                  "Classifier-free guidance weight (default: the model's, from its file; 2.5 if "
                  "it names none)");
}

// --sampler, --switch-t and --context, shared by generate, render, probe and eval run.
inline void add_sampler_options(CLI::App* sub, std::string& sampler, std::optional<int>& switch_t,
                                std::string& context) {
  sub->add_option("--context", context,
                  "What a prompt's crop sees of the body parts it does not drive (STMC modes): "
                  "shared (the composed timeline, as the reference) or own (its own state, as "
                  "SINC; docs/composition.md); default: the model's, else shared");
  sub->add_option("--sampler", sampler,
                  "ddpm (the reference), ddim, ddpm-textbook (DDPM with sigma = sqrt of the "
                  "posterior variance) or hybrid (DDIM steps for t >= --switch-t, then ddpm); "
                  "default: the model's (its \"sampling\" metadata), else ddpm");
  sub->add_option("--switch-t", switch_t,
                  "hybrid sampler: the step where DDPM takes over (default: the model's, else "
                  "T/2)");
}

struct SamplingCliOptions {
  std::string mode;             // empty: stmc
  std::string sampler;          // empty: the model's (its "sampling" metadata, else ddpm)
  std::optional<int> switch_t;  // hybrid's switch step; unset: the model's, else T / 2
  std::string context;          // empty: the model's (else shared)
  int steps = 0;
  std::optional<double> guidance;  // unset: the model's (its "sampling" metadata, else 2.5)
  std::optional<double> overlap;   // unset: the timeline's own, else 0.5 s
  bool no_cleanup = false;         // the motion as decoded: no one-skeleton fit, no foot clean-up
  std::string skeleton;            // empty: fit (stmc/cleanup.h SkeletonSource)
};

// --no-cleanup and --skeleton (docs/cleanup.md).
inline void add_cleanup_options(CLI::App* sub, bool& no_cleanup, std::string& skeleton) {
  sub->add_flag("--no-cleanup", no_cleanup,
                "Return the motion as decoded: no one-skeleton fit, no foot-contact clean-up");
  sub->add_option("--skeleton", skeleton,
                  "How the decoded joints and rotations become one skeleton: rotations (default; "
                  "the decoded rotations, de-jittered) or fit (rotations fitted to the joints)")
      ->check(CLI::IsMember({"fit", "rotations"}));
}

inline void add_sampling_options(CLI::App* sub, SamplingCliOptions& o) {
  sub->add_option("--mode", o.mode, "stmc (default), sinc, sinc-lerp, onetext or singletrack");
  sub->add_option("--overlap", o.overlap,
                  "Transition overlap in seconds (default: the timeline's, else 0.5)");
  add_guidance_option(sub, o.guidance);
  sub->add_option("--steps", o.steps, "Denoising steps (DDIM; DDPM runs all of them)");
  add_sampler_options(sub, o.sampler, o.switch_t, o.context);
  add_cleanup_options(sub, o.no_cleanup, o.skeleton);
}

// "guidance W" for a summary line, with " (the model's)" when none was asked for.
inline std::string describe_guidance(const std::optional<double>& asked, const Engine& engine) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "guidance %g%s", asked.value_or(engine.default_guidance()),
                asked ? "" : " (the model's)");
  return buf;
}

// "sampler S[ from t = N]" for a summary line, with " (the model's)" when none was asked for.
inline std::string describe_sampler(const std::string& asked,
                                    const std::optional<int>& asked_switch, const Engine& engine) {
  const SamplerKind k = asked.empty() ? engine.default_sampler() : parse_sampler_kind(asked);
  std::string s = "sampler " + sampler_kind_name(k);
  if (k == SamplerKind::kHybrid)
    s += " (DDIM to t = " + std::to_string(asked_switch.value_or(engine.default_switch_t())) + ")";
  if (asked.empty()) s += " (the model's)";
  return s;
}

// "context C" for a summary line, with " (the model's)" when none was asked for.
inline std::string describe_context(const std::string& asked, const Engine& engine) {
  return "context " + (asked.empty() ? crop_context_name(engine.default_context()) : asked) +
         (asked.empty() ? " (the model's)" : "");
}

// Mode, sampler, overlap, guidance and steps into `g` (names checked by the engine's parsers).
inline void apply_sampling(const SamplingCliOptions& o, GenerateOptions& g) {
  g.mode = parse_generation_mode(o.mode.empty() ? "stmc" : o.mode);
  if (!o.sampler.empty()) g.sampler = parse_sampler_kind(o.sampler);
  g.switch_t = o.switch_t;
  if (!o.context.empty()) g.context = parse_crop_context(o.context);
  g.overlap_s = o.overlap;
  g.guidance = o.guidance;
  g.steps = o.steps;
  g.cleanup = !o.no_cleanup;
  if (!o.skeleton.empty()) g.cleanup_options.skeleton = parse_skeleton_source(o.skeleton);
}

}  // namespace stmc::app
