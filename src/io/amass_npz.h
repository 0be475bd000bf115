// AMASS-style .npz export/import of a Motion (numpy.load-able).
//
// Arrays (all float64 unless noted), Z-up metres as AMASS:
//   poses            (T, 72)  SMPL axis-angle (rad): 24 joints x 3, joint 0 = global orient,
//                             joints 1..21 the body, 22/23 (hands) zero. The first 66 values are
//                             what the STMC pipeline reads (poses[:, :66]).
//   trans            (T, 3)   the PELVIS position (m), as the reference decoder returns it
//                             (spec §6), not SMPL's `transl`: to pose an SMPL body model exactly,
//                             subtract that model's rest pelvis J0 (a constant).
//   mocap_framerate  ()       frames per second (20 for STMC).
//   joints           (T, 24, 3) joint positions (m), SMPL order (22 body joints + hands).
//   betas            (16,)    zeros: STMC uses the neutral SMPL-H body without shape (spec §6).
//   gender           ()       '<U7' "neutral".
// The reader needs poses (T, >= 66: extra columns such as SMPL-H hands are ignored), trans
// (T, 3), joints (T, 24, 3) (real AMASS files have no joints: run them through the SMPL-H body
// first) and mocap_framerate (or mocap_frame_rate); any float or integer dtype.
#pragma once

#include <string>

#include "io/npz.h"
#include "stmc/motion.h"

namespace stmc::io {

Npz motion_to_amass_npz(const Motion& motion);
// Errors: Error(kFormat) naming `label` and the array (missing, wrong shape, non-finite).
Motion motion_from_amass_npz(const Npz& npz, const std::string& label);

Motion load_amass_npz(const std::string& path);

}  // namespace stmc::io
