// `stmc export INPUT -o OUT [-o OUT2 ...]`: converts a motion between formats (docs/formats.md).
//   INPUT: a motion JSON (.json) or an AMASS-style .npz with joints; or --demo NAME for a
//          procedural motion made without a model (motion/synthetic_motion.h).
//   OUT:   .bvh, .npz or .json, chosen by the extension.
// Everything is read, validated and serialised in memory before the first file is written;
// each file is written atomically, and if writing one fails the outputs already written by
// this run are removed, so a failed run leaves no output behind.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "command.h"
#include "core/file_util.h"
#include "io/amass_npz.h"
#include "io/bvh_writer.h"
#include "io/motion_json.h"
#include "motion/synthetic_motion.h"
#include "stmc/error.h"

namespace {

using namespace stmc;

struct ExportOptions {
  std::string input;
  std::string demo;
  int demo_frames = 120;
  std::vector<std::string> outputs;
  bool quiet = false;
};

Motion read_input(const ExportOptions& o) {
  if (!o.demo.empty()) {
    if (!o.input.empty()) throw_invalid("give either INPUT or --demo, not both");
    return motion::make_synthetic_motion(o.demo, o.demo_frames);
  }
  if (o.input.empty()) throw_invalid("no input: give a motion file (.json or .npz) or --demo NAME");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.input, ec))
    throw_invalid(o.input + ": no such file (the input must be a motion .json or .npz)");
  const std::string ext = core::file_extension(o.input);
  if (ext == "json") return io::load_motion_json(o.input);
  if (ext == "npz") return io::load_amass_npz(o.input);
  throw_invalid(o.input + ": unknown input format '." + ext +
                "' (expected a motion .json or an AMASS-style .npz)");
}

std::string serialize(const Motion& m, const std::string& path, const std::string& ext) {
  if (ext == "bvh") {
    io::BvhWriteReport report;
    std::string text = io::write_bvh(m, &report);
    if (report.max_joint_error_m > 0.02)
      std::fprintf(stderr,
                   "warning: %s: BVH joints differ from the motion's by up to %.1f cm (its bone "
                   "lengths vary over time; the BVH skeleton has fixed bones)\n",
                   path.c_str(), 100 * report.max_joint_error_m);
    return text;
  }
  if (ext == "npz") return io::motion_to_amass_npz(m).serialize(true);
  return io::write_motion_json(m);
}

int run_export(const ExportOptions& o) {
  if (o.outputs.empty())
    throw_invalid("no output: give at least one -o FILE (.bvh, .npz or .json)");
  for (size_t i = 0; i < o.outputs.size(); ++i) {
    const std::string ext = core::file_extension(o.outputs[i]);
    if (ext != "bvh" && ext != "npz" && ext != "json")
      throw_invalid(o.outputs[i] + ": unknown output format '." + ext +
                    "' (expected .bvh, .npz or .json)");
    const auto parent = std::filesystem::path(o.outputs[i]).parent_path();
    std::error_code ec;
    if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
      throw_invalid(o.outputs[i] + ": the folder " + parent.string() + " does not exist");
    for (size_t k = 0; k < i; ++k)
      if (std::filesystem::weakly_canonical(o.outputs[k]) ==
          std::filesystem::weakly_canonical(o.outputs[i]))
        throw_invalid(o.outputs[i] + ": given twice as an output");
  }
  const Motion m = read_input(o);
  std::vector<std::string> data;
  for (const auto& out : o.outputs) data.push_back(serialize(m, out, core::file_extension(out)));

  std::vector<std::string> written;
  try {
    for (size_t i = 0; i < o.outputs.size(); ++i) {
      core::write_file_atomic(o.outputs[i], data[i]);
      written.push_back(o.outputs[i]);
    }
  } catch (...) {
    std::error_code ec;
    for (const auto& w : written) std::filesystem::remove(w, ec);
    throw;
  }
  if (!o.quiet)
    for (const auto& out : o.outputs)
      std::printf("wrote %s (%d frames, %.4g fps)\n", out.c_str(), m.n_frames, m.fps);
  return app::kExitOk;
}

STMC_REGISTER_COMMAND(
    "export", "Convert a motion to BVH, AMASS-style npz or motion JSON", [](CLI::App* sub) {
      auto o = std::make_shared<ExportOptions>();
      sub->add_option("input", o->input,
                      "Motion file: motion JSON (.json) or AMASS-style .npz with joints");
      sub->add_option("-o,--output", o->outputs,
                      "Output file(s); format from the extension: .bvh .npz .json")
          ->required();
      std::string demo_help = "Export a procedural demo motion instead of INPUT:";
      for (const auto& n : motion::synthetic_motion_names()) demo_help += " " + n;
      sub->add_option("--demo", o->demo, demo_help);
      sub->add_option("--frames", o->demo_frames, "Frames of the demo motion (20 fps)")
          ->check(CLI::Range(1, 100000));
      sub->add_flag("-q,--quiet", o->quiet, "Do not print the files written");
      return [o] { return run_export(*o); };
    });

}  // namespace
