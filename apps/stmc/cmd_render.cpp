// `stmc render INPUT -o OUT.gif|.mp4|.png`: pictures of a motion without a browser
// (docs/render.md). INPUT is a timeline (generated here with the model, like `stmc generate`)
// or a motion file (.json motion, .npz, .bvh; its timeline may be given with --timeline).
// --compare draws a second method (a generation mode, or a second motion file) beside the
// first, each under its name: the paper's perceptual-study layout. Every option, file and the
// model are checked before generation starts (exit 2, nothing written); the output is written
// atomically.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_generation.h"
#include "cli_timeline.h"
#include "command.h"
#include "core/file_util.h"
#include "progress_bar.h"
#include "render/motion_renderer.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "stmc/timeline.h"
#ifdef STMC_WITH_TORCH
#include "stmc/engine.h"
#include "stmc/shipped_models.h"
#endif

namespace {

using namespace stmc;

struct RenderCliOptions {
  std::string input;
  std::string output;
  std::string timeline;  // for a motion input
  std::string compare;   // a mode or a second motion file
  std::vector<std::string> names;
  app::ModelCliOptions files;
  app::SamplingCliOptions sampling;  // mode empty: stmc (and none given, for a motion input)
  uint64_t seed = 0;
  int threads = 1;
  int index = -1;
  std::string size = "640x480";
  int fps = 0;
  int frame = -1;
  bool quiet = false;
};

// "640x480" -> (640, 480); range checks are the renderer's.
void parse_size(const std::string& s, int* w, int* h) {
  const auto x = s.find_first_of("xX");
  auto number = [&](const std::string& part) {
    if (part.empty() || part.size() > 6 ||
        part.find_first_not_of("0123456789") != std::string::npos)
      throw_invalid("--size '" + s + "': expected WIDTHxHEIGHT in pixels, e.g. 640x480");
    return std::stoi(part);
  };
  if (x == std::string::npos)
    throw_invalid("--size '" + s + "': expected WIDTHxHEIGHT in pixels, e.g. 640x480");
  *w = number(s.substr(0, x));
  *h = number(s.substr(x + 1));
}

// Motion files by extension; a .json is a motion when it says "format": "stmc-motion"
// (docs/formats.md), else a timeline (docs/timeline-format.md).
bool is_motion_file(const std::string& path) {
  const std::string ext = core::file_extension(path);
  if (ext == "npz" || ext == "bvh") return true;
  if (ext != "json") return false;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw_invalid(path + ": no such file");
  const auto j = nlohmann::json::parse(core::read_file(path), nullptr, /*allow_exceptions=*/false);
  return j.is_object() && j.contains("format") && j["format"].is_string() &&
         j["format"].get<std::string>() == "stmc-motion";
}

Timeline pick_timeline(const std::string& path, int index) {
  Timeline tl = app::pick_timeline(path, index);
  validate_timeline(tl);
  return tl;
}

std::string file_label(const std::string& path) {
  return std::filesystem::path(path).stem().string();
}

#ifdef STMC_WITH_TORCH
// The method names the paper's figures use.
std::string mode_title(GenerationMode m) {
  switch (m) {
    case GenerationMode::kStmc:
      return "STMC";
    case GenerationMode::kSinc:
      return "SINC";
    case GenerationMode::kSincLerp:
      return "SINC (lerp)";
    case GenerationMode::kOneText:
      return "One Text";
    case GenerationMode::kSingleTrack:
      return "Single track";
  }
  return "?";
}

std::optional<GenerationMode> try_mode(const std::string& name) {
  try {
    return parse_generation_mode(name);
  } catch (const Error&) {
    return std::nullopt;
  }
}
#endif

int run_render(const RenderCliOptions& o) {
  render::RenderOptions ro;
  parse_size(o.size, &ro.width, &ro.height);
  ro.fps = o.fps;
  ro.frame = o.frame;
  ro.threads = o.threads;
  render::check_render_output(o.output, ro);
  if (o.names.size() > 2) throw_invalid("--name: at most two names (one per side)");

  render::RenderScene scene;
  const bool motion_input = is_motion_file(o.input);
  if (motion_input) {
    if (!o.sampling.mode.empty())
      throw_invalid("--mode applies to a timeline input; " + o.input + " is already a motion");
    if (!o.compare.empty() && !is_motion_file(o.compare))
      throw_invalid("--compare " + o.compare +
                    ": with a motion input, compare with a second motion file (.json .npz .bvh)");
    if (!o.timeline.empty()) scene.timeline = pick_timeline(o.timeline, o.index);
    scene.panels.push_back(
        {o.compare.empty() ? "" : file_label(o.input), load_motion_file(o.input)});
    if (!o.compare.empty())
      scene.panels.push_back({file_label(o.compare), load_motion_file(o.compare)});
  } else {
#ifdef STMC_WITH_TORCH
    if (!o.timeline.empty())
      throw_invalid("--timeline is for a motion input; " + o.input + " is the timeline itself");
    GenerateOptions g;
    app::apply_sampling(o.sampling, g);
    g.seed = o.seed;
    g.threads = o.threads;
    Timeline tl = pick_timeline(o.input, o.index);
    // The second side: another mode with the same seed, or a motion file made elsewhere.
    std::optional<GenerationMode> compare_mode;
    std::optional<Motion> compare_motion;
    if (!o.compare.empty()) {
      compare_mode = try_mode(o.compare);
      if (!compare_mode) {
        if (!is_motion_file(o.compare))
          throw_invalid("--compare " + o.compare +
                        ": neither a mode (stmc, sinc, sinc-lerp, onetext, singletrack) nor a "
                        "motion file (.json .npz .bvh)");
        compare_motion = load_motion_file(o.compare);
      }
    }
    app::fill_body_parts(tl, o.files.bodyparts_model);
    Engine engine = Engine::load(o.files.model.empty() ? default_generator_model() : o.files.model,
                                 o.files.text_table);
    for (const auto& w : engine.text_warnings(tl)) std::fprintf(stderr, "warning: %s\n", w.c_str());
    auto generate = [&](GenerationMode mode) {
      GenerateOptions gm = g;
      gm.mode = mode;
      app::ProgressBar bar(mode_title(mode));
      if (!o.quiet) gm.progress = [&bar](int step, int total) { bar.update(step, total); };
      return engine.generate(tl, gm);
    };
    scene.panels.push_back({o.compare.empty() ? "" : mode_title(g.mode), generate(g.mode)});
    if (compare_mode) scene.panels.push_back({mode_title(*compare_mode), generate(*compare_mode)});
    if (compare_motion) scene.panels.push_back({file_label(o.compare), std::move(*compare_motion)});
    scene.timeline = std::move(tl);
#else
    throw_invalid(o.input +
                  " is a timeline, and this stmc was built without libtorch so it cannot "
                  "generate; render a motion file (.json .npz .bvh) instead");
#endif
  }
  for (size_t i = 0; i < o.names.size(); ++i)
    if (i < scene.panels.size()) scene.panels[i].title = o.names[i];

  const render::RenderStats st = render::render_to_file(scene, o.output, ro);
  if (!o.quiet)
    std::printf(
        "wrote %s (%s, %d frame(s), %dx%d, %.1f KB): %.1f ms/frame drawing, %.1f ms/frame "
        "encoding\n",
        o.output.c_str(), st.codec.c_str(), st.frames, ro.width, ro.height, st.bytes / 1024.0,
        1000 * st.paint_s / st.frames, 1000 * st.encode_s / st.frames);
  return app::kExitOk;
}

STMC_REGISTER_COMMAND(
    "render", "Draw a motion (or generate one from a timeline) as a GIF, MP4 or PNG",
    [](CLI::App* sub) {
      auto o = std::make_shared<RenderCliOptions>();
      sub->add_option("input", o->input,
                      "A timeline (text or JSON; generated with the model) or a motion file "
                      "(motion .json, .npz, .bvh)")
          ->required();
      sub->add_option("-o,--output", o->output,
                      "Picture: .gif or .mp4 (animation), .png (one frame)")
          ->required();
      sub->add_option("--timeline", o->timeline, "The timeline drawn under a motion input");
      sub->add_option("--compare", o->compare,
                      "Draw a second method beside the first: a mode (sinc, onetext, ...) for a "
                      "timeline input, or a second motion file");
      sub->add_option("--name", o->names, "Names shown over the two sides (repeat for each)");
      app::add_model_options(sub, o->files);
      app::add_sampling_options(sub, o->sampling);
      sub->add_option("--seed", o->seed, "Random seed (both sides use the same one)");
      sub->add_option("--threads", o->threads, "CPU threads for the model and the MP4 encoder (1)")
          ->check(CLI::Range(0, 256));
      sub->add_option("--index", o->index, "Which timeline of the file (0-based)");
      sub->add_option("--size", o->size, "Picture size WIDTHxHEIGHT in pixels (640x480)");
      sub->add_option("--fps", o->fps, "Frame rate of a GIF/MP4 (default: the motion's, 20)");
      sub->add_option("--frame", o->frame, "PNG: the motion frame drawn (default: the middle one)");
      sub->add_flag("-q,--quiet", o->quiet, "No progress bar or summary");
      return [o] { return run_render(*o); };
    });

}  // namespace
