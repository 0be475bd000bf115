// Time reversal of SMPL motions for training-data augmentation (docs/data.md, "Time-reversed
// copies"): frame t of the result is frame T-1-t of the input. A forward walk played backwards
// is a backward walk with the same stance and swing phases (each foot still rests while it is
// on the floor), so the dataset builder can add reversed forward walks as extra "walk
// backwards" examples (`stmc data build --reverse walk=walk_backwards`). Reversing twice is the
// identity.
#pragma once

#include "stmc/motion.h"

namespace stmc::motion {

// All three arrays of a Motion (validated first) in reverse frame order; fps and n_frames kept.
Motion reverse_motion(const Motion& motion);

}  // namespace stmc::motion
