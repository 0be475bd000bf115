// Physical measures on a decoded motion (joints [T, 24, 3], Z-up metres) for the motion probes
// (`stmc probe`, docs/probes.md). Torch-free. Frame ranges are [f0, f1) and clamped to the
// motion; a range with fewer frames than a measure needs gives 0 (documented per function).
#pragma once

#include <array>

#include "stmc/motion.h"

namespace stmc::probe {

// SMPL joint indices (src/motion/skeleton.h names).
enum Joint : int {
  kPelvis = 0,
  kLeftHip = 1,
  kRightHip = 2,
  kLeftKnee = 4,
  kRightKnee = 5,
  kLeftAnkle = 7,
  kRightAnkle = 8,
  kLeftFoot = 10,
  kRightFoot = 11,
  kNeck = 12,
  kHead = 15,
  kLeftShoulder = 16,
  kRightShoulder = 17,
  kLeftElbow = 18,
  kRightElbow = 19,
  kLeftWrist = 20,
  kRightWrist = 21
};

using V3 = std::array<double, 3>;

V3 joint(const Motion& m, int frame, int j);
// Unit horizontal facing direction at a frame: (left hip - right hip) x up, in the XY plane.
V3 facing(const Motion& m, int frame);

struct Range {
  int f0 = 0, f1 = 0;  // [f0, f1) frames
};
Range whole(const Motion& m);
Range seconds(const Motion& m, double s0, double s1);  // frames of [s0, s1) seconds, clamped

// Pelvis displacement from f0 to f1-1 along the facing direction at f0 (averaged over its first
// 5 frames), divided by the duration (m/s): > 0 forwards, < 0 backwards.
double forward_speed(const Motion& m, Range r);
// Mean horizontal pelvis speed over 0.5 s windows (m/s), direction-free (turns included).
double horizontal_speed(const Motion& m, Range r);
// Total change of the facing angle (degrees, unwrapped): > 0 counter-clockwise seen from
// above, i.e. a turn to the person's left.
double heading_change_deg(const Motion& m, Range r);
// How often the feet swap which one is in front (ankles along the facing direction), counting a
// swap only when each foot leads by more than `min_lead` m (hysteresis): ~2 per stride.
int foot_alternations(const Motion& m, Range r, double min_lead = 0.05);
// Fraction of frames where joint a is higher than joint b (plus `margin` m).
double fraction_above(const Motion& m, Range r, int a, int b, double margin = 0.0);
// Reversals of a wrist's side-to-side motion: its lateral coordinate relative to its shoulder
// in the body frame, counting turning points that differ from the previous one by more than
// `min_swing` m. A wave of 2 s gives a handful.
int lateral_reversals(const Motion& m, Range r, int wrist, int shoulder, double min_swing = 0.04);
// Lowest height (m) of joint j above the floor (z = 0) over the range.
double min_height(const Motion& m, Range r, int j);
// Height of joint j: its drop (m, >= 0) from the mean of the range's first 5 frames to the
// lowest point, and the drop still left over the last 5 frames (0 when it came back up).
struct DropReturn {
  double drop = 0, final_drop = 0;
};
DropReturn drop_and_return(const Motion& m, Range r, int j);
// The same from the highest point of the range's first `lead_s` seconds instead of the mean of
// its first 5 frames: for motions that start at once (an artist's sit-down is seated within
// 0.3 s, so the 5-frame mean is already on the way down).
DropReturn drop_from_top(const Motion& m, Range r, int j, double lead_s = 0.5);
// Largest horizontal distance of the pelvis from its first-frame position (m).
double max_pelvis_excursion(const Motion& m, Range r);
// Frames in which all four foot joints (ankles, feet) are more than `clearance` m above the
// motion's standing level (the median over frames of the lowest foot joint).
int airborne_frames(const Motion& m, Range r, double clearance = 0.08);
// Rise of the pelvis (m) above its median height: the maximum over the range.
double pelvis_rise(const Motion& m, Range r);

// The new actions of issue 26 (docs/probes.md, "New actions").
// Kick: the largest height (m) of a foot joint (ankle or foot) above the other leg's knee over
// the range, max over both legs (< 0: never above).
double foot_above_other_knee(const Motion& m, Range r);
// Punch: how far (m) a wrist gets ahead of its shoulder along the facing direction at its peak,
// and how far ahead it still is over the range's last 5 frames (a punch comes back); the wrist
// with the larger peak.
struct Reach {
  double peak = 0, final = 0;
  int wrist = kRightWrist;
};
Reach forward_reach(const Motion& m, Range r);
// Clap: how many times the wrists meet: their distance falls below `meet` m, counted again only
// after it has opened to more than `open` m.
int wrist_meetings(const Motion& m, Range r, double meet = 0.10, double open = 0.20);
// Jumping jacks: cycles of "open" (both wrists above the head and the ankles more than
// `feet_apart` m apart) then "closed" (both wrists below the shoulders).
int jumping_jack_cycles(const Motion& m, Range r, double feet_apart = 0.40);
// Pick up: the lowest wrist height minus the mean knee height at that frame (m, < 0: a wrist
// went below knee height).
double wrist_below_knee(const Motion& m, Range r);
// Throw: the peak forward speed (m/s, along the facing direction) of a wrist in frames after it
// was above its shoulder: the arm winds up high and releases forward. Max over both wrists.
double throw_release_speed(const Motion& m, Range r);
// Point: frames (s) in which one arm is stretched (wrist-shoulder distance at least 0.85 of the
// arm's own upper-arm + forearm length) with the wrist between 0.35 m below and 0.3 m above
// its shoulder, the longest run for either arm.
double pointing_seconds(const Motion& m, Range r);

// Realism.
// Mean horizontal speed (m/s) of the supporting foot (the lower of the two toe-base joints) over
// the frame steps where it is in contact (below `contact_height` m at both ends of the step); 0
// when never in contact.
// `contact_frames` (if given) receives the number of contact steps.
double foot_skating(const Motion& m, double contact_height = 0.05, int* contact_frames = nullptr);
// Bone-length drift: the mean over the 21 bones of (std / mean) of the bone's length over time.
double bone_length_drift(const Motion& m);
// Deepest point of any foot joint below the floor (m, >= 0) and the fraction of frames with a
// foot joint more than `tolerance` m below it.
struct Penetration {
  double max_depth = 0, fraction = 0;
};
Penetration floor_penetration(const Motion& m, double tolerance = 0.03);

}  // namespace stmc::probe
