// `stmc export INPUT -o OUT [-o OUT2 ...]`: converts a motion between formats (docs/formats.md).
//   INPUT: a motion JSON (.json), an AMASS-style .npz with joints or a BVH written by stmc; or
//          --demo NAME for a procedural motion made without a model (motion/synthetic_motion.h).
//   OUT:   .bvh, .glb, .npz or .json, chosen by the extension.
// All or nothing (stmc/motion_files.h): bad input exits 2 before any file is written, and a
// failed write removes the outputs already written.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "motion/synthetic_motion.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"

namespace {

using namespace stmc;

struct ExportOptions {
  std::string input;
  std::string demo;
  int demo_frames = 120;
  std::vector<std::string> outputs;
  bool quiet = false;
};

int run_export(const ExportOptions& o) {
  check_output_paths(o.outputs);
  if (!o.demo.empty() && !o.input.empty()) throw_invalid("give either INPUT or --demo, not both");
  if (o.demo.empty() && o.input.empty())
    throw_invalid("no input: give a motion file (.json, .npz or .bvh) or --demo NAME");
  const Motion m = o.demo.empty() ? load_motion_file(o.input)
                                  : motion::make_synthetic_motion(o.demo, o.demo_frames);
  const auto result = save_motion_files(m, o.outputs);
  for (const auto& w : result.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (!o.quiet)
    for (const auto& out : o.outputs)
      std::printf("wrote %s (%d frames, %.4g fps)\n", out.c_str(), m.n_frames, m.fps);
  return app::kExitOk;
}

STMC_REGISTER_COMMAND(
    "export", "Convert a motion to BVH, glTF (.glb), AMASS-style npz or motion JSON",
    [](CLI::App* sub) {
      auto o = std::make_shared<ExportOptions>();
      sub->add_option("input", o->input,
                      "Motion file: motion JSON (.json), AMASS-style .npz with joints, or a .bvh "
                      "with the SMPL joint names (as stmc writes it)");
      sub->add_option("-o,--output", o->outputs,
                      "Output file(s); format from the extension: .bvh .glb .npz .json")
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
