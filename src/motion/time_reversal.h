// Time reversal of SMPL motions for training-data augmentation (docs/data.md, "Time-reversed
// copies"): frame t of the result is frame T-1-t of the input. A forward walk played backwards
// is a backward walk with the same stance and swing phases (each foot still rests while it is
// on the floor), so the dataset builder can add reversed forward walks as extra "walk
// backwards" examples (`stmc data build --reverse walk=walk_backwards`). Reversing twice is the
// identity. `hold_ends` pads a short clip with stillness (`stmc data build --pad-short`).
#pragma once

#include "stmc/motion.h"

namespace stmc::motion {

// All three arrays of a Motion (validated first) in reverse frame order; fps and n_frames kept.
Motion reverse_motion(const Motion& motion);

// The motion (validated first) with its first frame repeated `before` times ahead of it and its
// last frame `after` times behind it: poses, trans and joints copied, so the held frames stand
// still where the clip starts and ends. before, after >= 0.
Motion hold_ends(const Motion& motion, int before, int after);

// The mean speed (m/s) of the joints between frames `a` and `b` (adjacent): how far a clip's
// end is from rest.
double mean_joint_speed(const Motion& motion, int a, int b);

}  // namespace stmc::motion
