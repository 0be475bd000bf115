// Diagnostic (issue 18): how each crop's x0 prediction moves the arms over the denoising steps.
//   compose_trace MODEL TIMELINE START_FRAME END_FRAME [--mode stmc|sinc] [--sampler ddpm|ddim]
//                 [--seed N] [--guidance W] [--context shared|own]
// For every step t and every crop (and STMC's combine, crop -1), over the crop's frames inside
// [START_FRAME, END_FRAME): the share of frames whose wrist is above its shoulder and the mean
// wrist − shoulder height (m), left and right, as TSV on stdout. Features are the model's raw
// output (local joint z is relative to the pelvis, spec §6), so no decoding is involved.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "motion/smplrifke.h"
#include "stmc/engine.h"
#include "stmc/timeline.h"

namespace {

// SMPL joint j (1..23) -> its local-joint z feature.
int local_z(int joint) {
  return stmc::motion::smplrifke::kLocalJoints + 3 * (joint - 1) + 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr,
                 "usage: %s MODEL TIMELINE START_FRAME END_FRAME [--mode M] "
                 "[--sampler S] [--seed N] [--guidance W]\n",
                 argv[0]);
    return 2;
  }
  const std::string model = argv[1], timeline = argv[2];
  const int w0 = std::atoi(argv[3]), w1 = std::atoi(argv[4]);
  stmc::GenerateOptions o;
  o.threads = 1;
  for (int i = 5; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--mode")
      o.mode = stmc::parse_generation_mode(v);
    else if (k == "--sampler")
      o.sampler = stmc::parse_sampler_kind(v);
    else if (k == "--context")
      o.context = stmc::parse_crop_context(v);
    else if (k == "--seed")
      o.seed = std::strtoull(v.c_str(), nullptr, 10);
    else if (k == "--guidance")
      o.guidance = std::atof(v.c_str());
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  stmc::Engine engine = stmc::Engine::load(model);
  const auto tls = stmc::read_timelines_file(timeline);
  const int lw = local_z(20), ls = local_z(16), rw = local_z(21), rs = local_z(17);
  std::printf("t\tcrop\ttext\tstart\tn\tleft_up\tleft_dz\tright_up\tright_dz\n");
  o.on_prediction = [&](const stmc::CropPrediction& p) {
    int n = 0, lu = 0, ru = 0;
    double ld = 0, rd = 0;
    for (int f = 0; f < p.n_frames; ++f) {
      const int g = p.start + f;
      if (g < w0 || g >= w1) continue;
      const float* x = p.x0 + static_cast<size_t>(f) * p.n_features;
      ++n;
      lu += x[lw] > x[ls];
      ru += x[rw] > x[rs];
      ld += x[lw] - x[ls];
      rd += x[rw] - x[rs];
    }
    if (n == 0) return;
    std::printf("%d\t%d\t%s\t%d\t%d\t%.3f\t%.3f\t%.3f\t%.3f\n", p.t, p.crop,
                p.crop < 0 ? "<combined>" : (p.text.empty() ? "<uncond>" : p.text.c_str()), p.start,
                n, double(lu) / n, ld / n, double(ru) / n, rd / n);
  };
  engine.generate(tls.front(), o);
  return 0;
}
