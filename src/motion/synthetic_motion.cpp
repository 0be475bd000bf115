#include "motion/synthetic_motion.h"

#include <cmath>

#include "motion/kinematics.h"
#include "motion/rest_pose.h"
#include "motion/rotation.h"
#include "stmc/error.h"

namespace stmc::motion {

namespace {

constexpr double kDeg = M_PI / 180.0;

struct Pose {
  std::array<Mat3, kNumBodyJoints> local;
  Pose() { local.fill(Mat3::identity()); }
};

// Arms hang down from the T-pose: left arm (+X) turns about +Y, right arm about -Y.
Mat3 arm_down(bool left, double angle) {
  return rot_y(left ? angle : -angle);
}

Pose walk_pose(double phase, double heading, double lean) {
  Pose p;
  // Heading turns the figure about Z; its forward is Rz(heading) (0, -1, 0).
  p.local[0] = rot_z(heading) * rot_x(lean);  // lean forward (-Y)
  const double s = std::sin(phase);
  // Hips: flexion moves the thigh forward (-Y), i.e. a negative rotation about X.
  const double hip_l = -25 * kDeg * s, hip_r = 25 * kDeg * s;
  p.local[1] = rot_x(hip_l - 5 * kDeg);
  p.local[2] = rot_x(hip_r - 5 * kDeg);
  // Knees bend backward (+X rotation), most while the leg swings forward.
  const double knee_l = (10 + 30 * std::max(0.0, std::sin(phase + 0.9))) * kDeg;
  const double knee_r = (10 + 30 * std::max(0.0, std::sin(phase + 0.9 + M_PI))) * kDeg;
  p.local[4] = rot_x(knee_l);
  p.local[5] = rot_x(knee_r);
  p.local[7] = rot_x(-0.5 * hip_l - 5 * kDeg);
  p.local[8] = rot_x(-0.5 * hip_r - 5 * kDeg);
  // Spine counter-rotates the pelvis a little.
  p.local[3] = rot_z(4 * kDeg * s);
  p.local[6] = rot_z(3 * kDeg * s);
  p.local[9] = rot_z(3 * kDeg * s) * rot_x(-lean);  // keep the chest upright
  // Arms swing opposite to the legs, elbows slightly bent forward.
  p.local[16] = rot_x(20 * kDeg * s) * arm_down(true, 75 * kDeg);
  p.local[17] = rot_x(-20 * kDeg * s) * arm_down(false, 75 * kDeg);
  p.local[18] = rot_z(-(15 + 10 * std::max(0.0, -s)) * kDeg);
  p.local[19] = rot_z((15 + 10 * std::max(0.0, s)) * kDeg);
  p.local[15] = rot_x(5 * kDeg * std::sin(2 * phase));
  return p;
}

Pose wave_pose(double time) {
  Pose p;
  p.local[16] = arm_down(true, 80 * kDeg);
  p.local[17] = rot_y(40 * kDeg);  // right arm raised above the shoulder (-X arm, up)
  const double w = std::sin(2 * M_PI * 1.5 * time);
  p.local[19] = rot_y(60 * kDeg + 25 * kDeg * w);  // forearm waves in the frontal plane
  p.local[21] = rot_y(10 * kDeg * w);
  p.local[12] = rot_z(5 * kDeg * w);
  p.local[15] = rot_x(-5 * kDeg);
  p.local[3] = rot_y(2 * kDeg * w);
  return p;
}

void append(Motion& m, const Pose& p, const Vec3& pelvis) {
  for (const Mat3& r : p.local) {
    const Vec3 aa = matrix_to_axis_angle(r);
    m.poses.insert(m.poses.end(), aa.begin(), aa.end());
  }
  m.trans.insert(m.trans.end(), pelvis.begin(), pelvis.end());
}

}  // namespace

const std::vector<std::string>& synthetic_motion_names() {
  static const std::vector<std::string> names = {"walk", "wave"};
  return names;
}

Motion make_synthetic_motion(const std::string& name, int n_frames, double fps) {
  if (n_frames < 1) throw_invalid("synthetic motion: n_frames must be at least 1");
  if (!(fps > 0)) throw_invalid("synthetic motion: fps must be positive");
  Motion m;
  m.fps = fps;
  m.n_frames = n_frames;
  const auto rest = rest_joints_from_lengths(default_bone_lengths());
  // Pelvis height that puts the ankles ~8 cm above the ground in the rest pose.
  const double pelvis_z = -rest[3 * 7 + 2] + 0.08;
  if (name == "walk") {
    const double speed = 1.1;            // m/s
    const double cadence = 0.9;          // strides per second (one stride = two steps)
    const double turn_total = M_PI / 2;  // left turn, centred in the clip
    double x = 0, y = 0;
    for (int t = 0; t < n_frames; ++t) {
      const double time = t / fps, u = n_frames > 1 ? double(t) / (n_frames - 1) : 0.0;
      const double heading = turn_total / (1 + std::exp(-12 * (u - 0.5)));  // smooth step
      const double phase = 2 * M_PI * cadence * time;
      const Vec3 fwd = rot_z(heading) * Vec3{0, -1, 0};
      if (t > 0) x += speed / fps * fwd[0], y += speed / fps * fwd[1];
      const double bob = 0.015 * std::cos(2 * phase);
      append(m, walk_pose(phase, heading, 4 * kDeg), {x, y, pelvis_z - 0.02 + bob});
    }
  } else if (name == "wave") {
    for (int t = 0; t < n_frames; ++t) append(m, wave_pose(t / fps), {0, 0, pelvis_z});
  } else {
    std::string known;
    for (const auto& n : synthetic_motion_names()) known += (known.empty() ? "" : ", ") + n;
    throw_invalid("unknown demo motion '" + name + "' (known: " + known + ")");
  }
  m.joints = forward_kinematics(m.poses, m.trans, rest, n_frames);
  return m;
}

}  // namespace stmc::motion
