// The rules of a generation request's options (include/stmc/engine.h), torch-free, so that the
// engine, the CLI and the server check a request in one place: the names of the modes and
// samplers, and every option's range for a model.
#include <cmath>
#include <cstdio>
#include <string>

#include "core/cpu_features.h"
#include "generation/request_text.h"
#include "stmc/engine.h"

namespace stmc {

namespace {

// "V is not in [LO, HI]" unless V is a finite number in the interval.
void check_range(const char* field, double v, double lo, double hi) {
  if (!std::isfinite(v) || v < lo || v > hi)
    throw OptionError(field, generation::number_text(v) + " is not in [" +
                                 generation::number_text(lo) + ", " + generation::number_text(hi) +
                                 "]");
}

}  // namespace

GenerationMode parse_generation_mode(const std::string& name) {
  if (name == "stmc") return GenerationMode::kStmc;
  if (name == "sinc") return GenerationMode::kSinc;
  if (name == "sinc-lerp" || name == "sinc_lerp") return GenerationMode::kSincLerp;
  if (name == "onetext") return GenerationMode::kOneText;
  if (name == "singletrack") return GenerationMode::kSingleTrack;
  throw OptionError("mode", "unknown mode '" + name +
                                "' (expected stmc, sinc, sinc-lerp, onetext or singletrack)");
}

SamplerKind parse_sampler_kind(const std::string& name) {
  if (name == "ddpm") return SamplerKind::kDdpm;
  if (name == "ddim") return SamplerKind::kDdim;
  if (name == "ddpm-textbook") return SamplerKind::kDdpmTextbook;
  if (name == "hybrid") return SamplerKind::kHybrid;
  throw OptionError(
      "sampler", "unknown sampler '" + name + "' (expected ddpm, ddim, ddpm-textbook or hybrid)");
}

std::string sampler_kind_name(SamplerKind kind) {
  switch (kind) {
    case SamplerKind::kDdpm:
      return "ddpm";
    case SamplerKind::kDdim:
      return "ddim";
    case SamplerKind::kDdpmTextbook:
      return "ddpm-textbook";
    case SamplerKind::kHybrid:
      return "hybrid";
  }
  return "?";
}

CropContext parse_crop_context(const std::string& name) {
  if (name == "shared") return CropContext::kShared;
  if (name == "own") return CropContext::kOwn;
  throw OptionError("context", "unknown crop context '" + name + "' (expected shared or own)");
}

std::string crop_context_name(CropContext context) {
  return context == CropContext::kOwn ? "own" : "shared";
}

WaypointMethod parse_waypoint_method(const std::string& name) {
  if (name == "projection") return WaypointMethod::kProjection;
  if (name == "gradient") return WaypointMethod::kGradient;
  if (name == "reconstruction") return WaypointMethod::kReconstruction;
  throw OptionError("waypoint_method", "unknown waypoint method '" + name +
                                           "' (expected projection, gradient or reconstruction)");
}

Precision parse_precision(const std::string& name) {
  if (name == "fp32") return Precision::kFp32;
  if (name == "bf16") return Precision::kBf16;
  throw OptionError("precision", "unknown precision '" + name + "' (expected fp32 or bf16)");
}

std::string precision_name(Precision precision) {
  return precision == Precision::kBf16 ? "bf16" : "fp32";
}

void validate_generate_options(const GenerateOptions& o, const GenerationLimits& limits) {
  const int T = limits.timesteps;
  const SamplerKind sampler = o.sampler.value_or(limits.default_sampler);
  if (o.switch_t && (*o.switch_t < 1 || *o.switch_t >= T))
    throw OptionError("switch_t",
                      std::to_string(*o.switch_t) + " is not in 1.." + std::to_string(T - 1));
  if (!o.switch_t && sampler == SamplerKind::kHybrid &&
      (limits.default_switch_t < 1 || limits.default_switch_t >= T))
    throw OptionError("switch_t", "the model's " + std::to_string(limits.default_switch_t) +
                                      " is not in 1.." + std::to_string(T - 1) + "; give one");
  if (o.overlap_s) check_range("overlap", *o.overlap_s, 0.0, kMaxOverlapSeconds);
  if (o.guidance) check_range("guidance", *o.guidance, 0.0, kMaxGuidance);
  check_range("edit_margin", o.edit_margin_s, 0.0, kMaxEditMarginSeconds);
  check_range("waypoint_hold_shift", o.waypoint_hold_shift, 0.0, 0.5);
  if (o.steps < 0 || o.steps > T)
    throw OptionError("steps", std::to_string(o.steps) + " is not in 0.." + std::to_string(T) +
                                   " (the model's diffusion steps; 0 means all)");
  if (is_ddpm(sampler) && o.steps != 0 && o.steps != T)
    throw OptionError("steps", "the " + sampler_kind_name(sampler) + " sampler runs all " +
                                   std::to_string(T) + " steps of the model; " +
                                   std::to_string(o.steps) + " steps need the ddim sampler");
  if (o.precision == Precision::kBf16 && !core::cpu_has_bf16())
    throw OptionError("precision",
                      "bf16 needs a CPU with AVX512-BF16 or AMX-BF16 instructions, which this "
                      "one lacks; use fp32");
}

int generation_steps(const GenerateOptions& o, const GenerationLimits& limits) {
  const SamplerKind sampler = o.sampler.value_or(limits.default_sampler);
  return is_ddpm(sampler) || o.steps == 0 ? limits.timesteps : o.steps;
}

}  // namespace stmc
