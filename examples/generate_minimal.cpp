// The smallest program that embeds stmc.cpp: it loads the shipped model, generates a two-track
// timeline (walking forward while the right hand waves) and writes it as BVH. It is built with
// include/ alone on its include path, so it can use nothing but the public headers.
//
//   generate_minimal OUT.bvh [MODEL]   # MODEL: default models/stmc-small.safetensors
#include <cstdio>
#include <string>
#include <vector>

#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "stmc/shipped_models.h"
#include "stmc/timeline.h"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s OUT.bvh [MODEL]\n", argv[0]);
    return 2;
  }
  try {
    const std::string model = argc > 2 ? argv[2] : stmc::default_generator_model();
    stmc::Engine engine = stmc::Engine::load(model);

    // A timeline in the reference's text format: text # start s # end s # body parts.
    const std::vector<stmc::Timeline> timelines = stmc::parse_timelines(
        "walk forward # 0 # 3 # legs\n"
        "wave the right hand # 1 # 2.5 # right arm\n",
        "example.txt");

    stmc::GenerateOptions options;  // the model's sampler, steps and guidance
    options.seed = 1;
    stmc::GenerateStats stats;
    const stmc::Motion motion = engine.generate(timelines.front(), options, &stats);

    stmc::save_motion_files(motion, {argv[1]});
    std::printf("%d frames at %g fps in %d steps (%.2f s) -> %s\n", motion.n_frames, motion.fps,
                stats.steps, stats.wall_s, argv[1]);
    return 0;
  } catch (const stmc::Error& e) {
    std::fprintf(stderr, "error (%s): %s\n", stmc::error_code_name(e.code()), e.what());
    return 1;
  }
}
