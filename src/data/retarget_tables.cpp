// The per-source joint tables of the retargeter (src/data/retarget.h). Joint names were read
// from the source files (docs/data.md, "Survey"). SMPL spine1..3 are points along the source's
// pelvis-to-neck chain at the arc-length fractions of our rest skeleton (retarget.cpp), so a
// source with one spine joint (ReActIdle) and one with four (iClone CC) both map.
#include <algorithm>

#include "data/retarget.h"
#include "stmc/error.h"

namespace stmc::data {
namespace {

JointTarget at(const std::string& name) {
  return JointTarget{{name}, 0};
}
JointTarget chain(std::vector<std::string> names) {
  return JointTarget{std::move(names), 0};
}

// Joint names of one source in SMPL order; "" = no target.
struct Names {
  std::string pelvis, hip_l, hip_r, knee_l, knee_r, ankle_l, ankle_r, foot_l, foot_r;
  std::vector<std::string> spine;  // pelvis ... neck
  std::string neck, head, head_top;
  std::string collar_l, collar_r, shoulder_l, shoulder_r, elbow_l, elbow_r, wrist_l, wrist_r;
  std::string hand_l, hand_r;
};

RetargetTable make(const std::string& name, UpAxis up, const Names& n) {
  RetargetTable t;
  t.name = name;
  t.up = up;
  auto set = [&](int j, const std::string& s) {
    if (!s.empty()) t.joints[j] = at(s);
  };
  set(0, n.pelvis);
  set(1, n.hip_l);
  set(2, n.hip_r);
  t.joints[3] = chain(n.spine);
  set(4, n.knee_l);
  set(5, n.knee_r);
  t.joints[6] = chain(n.spine);
  set(7, n.ankle_l);
  set(8, n.ankle_r);
  t.joints[9] = chain(n.spine);
  set(10, n.foot_l);
  set(11, n.foot_r);
  set(12, n.neck);
  set(13, n.collar_l);
  set(14, n.collar_r);
  set(15, n.head);
  set(16, n.shoulder_l);
  set(17, n.shoulder_r);
  set(18, n.elbow_l);
  set(19, n.elbow_r);
  set(20, n.wrist_l);
  set(21, n.wrist_r);
  set(22, n.hand_l);
  set(23, n.hand_r);
  if (!n.head_top.empty()) t.head_top = at(n.head_top);
  return t;
}

std::vector<RetargetTable> build_tables() {
  std::vector<RetargetTable> v;
  // Bandai Namco Research Motiondataset 1 and 2: Y-up, cm. Its End Sites have zero offsets, so
  // there is no hand or head-top point.
  v.push_back(make("bandai", UpAxis::kY,
                   {"Hips",
                    "UpperLeg_L",
                    "UpperLeg_R",
                    "LowerLeg_L",
                    "LowerLeg_R",
                    "Foot_L",
                    "Foot_R",
                    "Toes_L",
                    "Toes_R",
                    {"Hips", "Spine", "Chest", "Neck"},
                    "Neck",
                    "Head",
                    "",
                    "Shoulder_L",
                    "Shoulder_R",
                    "UpperArm_L",
                    "UpperArm_R",
                    "LowerArm_L",
                    "LowerArm_R",
                    "Hand_L",
                    "Hand_R",
                    "",
                    ""}));
  // ACCAD Male1 (MotionBuilder names): Y-up, cm.
  v.push_back(
      make("accad", UpAxis::kY, {"Hips",          "LeftUpLeg",
                                 "RightUpLeg",    "LeftLeg",
                                 "RightLeg",      "LeftFoot",
                                 "RightFoot",     "LeftToeBase",
                                 "RightToeBase",  {"Hips", "ToSpine", "Spine", "Spine1", "Neck"},
                                 "Neck",          "Head",
                                 "Head_end",      "LeftShoulder",
                                 "RightShoulder", "LeftArm",
                                 "RightArm",      "LeftForeArm",
                                 "RightForeArm",  "LeftHand",
                                 "RightHand",     "LeftHand_end",
                                 "RightHand_end"}));
  // ReActIdle (Blender rig): Y-up, m; no hands (the forearm's End Site is the wrist), no toes
  // joint (the foot's End Site is the toe), both shoulders start at the neck.
  v.push_back(make("reactidle", UpAxis::kY,
                   {"pelvis",
                    "thigh.L",
                    "thigh.R",
                    "shin.L",
                    "shin.R",
                    "foot.L",
                    "foot.R",
                    "foot.L_end",
                    "foot.R_end",
                    {"pelvis", "spine", "spine.001", "neck"},
                    "neck",
                    "face",
                    "",
                    "shoulder.L",
                    "shoulder.R",
                    "upper_arm.L",
                    "upper_arm.R",
                    "forearm.L",
                    "forearm.R",
                    "forearm.L_end",
                    "forearm.R_end",
                    "",
                    ""}));
  // iClone CC skeleton (DragonForgedTheArtist/IClone-CMU-Mocap): Y-up, cm. Twist and share
  // bones are ignored; the SMPL hand point is the index finger's first joint, as in SMPL-H.
  v.push_back(make("iclone", UpAxis::kY,
                   {"CC_Base_Hip",
                    "CC_Base_L_Thigh",
                    "CC_Base_R_Thigh",
                    "CC_Base_L_Calf",
                    "CC_Base_R_Calf",
                    "CC_Base_L_Foot",
                    "CC_Base_R_Foot",
                    "CC_Base_L_ToeBase",
                    "CC_Base_R_ToeBase",
                    {"CC_Base_Hip", "CC_Base_Waist", "CC_Base_Spine01", "CC_Base_Spine02",
                     "CC_Base_NeckTwist01"},
                    "CC_Base_NeckTwist01",
                    "CC_Base_Head",
                    "",
                    "CC_Base_L_Clavicle",
                    "CC_Base_R_Clavicle",
                    "CC_Base_L_Upperarm",
                    "CC_Base_R_Upperarm",
                    "CC_Base_L_Forearm",
                    "CC_Base_R_Forearm",
                    "CC_Base_L_Hand",
                    "CC_Base_R_Hand",
                    "CC_Base_L_Index1",
                    "CC_Base_R_Index1"}));
  // CMU ASF names (yuki-koyama/bvh11 resources, trials 131_*): Y-up, ASF units. Its "lhand" has
  // a zero offset from the wrist, so the SMPL hand point is LFingers.
  v.push_back(make("cmu-asf", UpAxis::kY,
                   {"Hips",          "LeftHip",
                    "RightHip",      "LeftKnee",
                    "RightKnee",     "LeftAnkle",
                    "RightAnkle",    "LeftToe",
                    "RightToe",      {"Hips", "lowerback", "Chest", "Chest2", "Neck"},
                    "Neck",          "Head",
                    "Head_end",      "LeftCollar",
                    "RightCollar",   "LeftShoulder",
                    "RightShoulder", "LeftElbow",
                    "RightElbow",    "LeftWrist",
                    "RightWrist",    "LFingers",
                    "RFingers"}));
  // CMU cgspeed conversion (una-dinosauria/cmu-mocap, ../shared/mocap-extra/cmu-trials).
  v.push_back(make("cmu-cgspeed", UpAxis::kY,
                   {"Hips",           "LeftUpLeg",
                    "RightUpLeg",     "LeftLeg",
                    "RightLeg",       "LeftFoot",
                    "RightFoot",      "LeftToeBase",
                    "RightToeBase",   {"Hips", "LowerBack", "Spine", "Spine1", "Neck"},
                    "Neck",           "Head",
                    "Head_end",       "LeftShoulder",
                    "RightShoulder",  "LeftArm",
                    "RightArm",       "LeftForeArm",
                    "RightForeArm",   "LeftHand",
                    "RightHand",      "LeftFingerBase",
                    "RightFingerBase"}));
  // The tables below are for the sources of ../shared/mocap-extra read through Assimp (FBX,
  // glTF) or the DeepMimic reader; their axes differ per exporter, so they are UpAxis::kAuto.
  // Finger bones, IK helpers (PoleTarget, FootIK), weapon slots (handslot) and mesh nodes are
  // never named, so they are ignored.
  //
  // Quaternius Blender-style rig (Men, Women, Alien, Knight: "HumanArmature"/"AlienArmature"):
  // Foot.L is the foot bone (head at the ankle, its end at the toes), the shin's end is the
  // ankle. Palm.L is the wrist; the fingers are not used.
  auto quaternius = [](const std::string& ankle_l, const std::string& ankle_r,
                       const std::string& foot_l, const std::string& foot_r,
                       const std::string& head_top, const std::string& wrist_l,
                       const std::string& wrist_r) {
    return Names{"Hips",
                 "UpperLeg.L",
                 "UpperLeg.R",
                 "LowerLeg.L",
                 "LowerLeg.R",
                 ankle_l,
                 ankle_r,
                 foot_l,
                 foot_r,
                 {"Hips", "Abdomen", "Torso", "Neck"},
                 "Neck",
                 "Head",
                 head_top,
                 "Shoulder.L",
                 "Shoulder.R",
                 "UpperArm.L",
                 "UpperArm.R",
                 "LowerArm.L",
                 "LowerArm.R",
                 wrist_l,
                 wrist_r,
                 "",
                 ""};
  };
  v.push_back(make("quaternius", UpAxis::kAuto,
                   quaternius("LowerLeg.L_end", "LowerLeg.R_end", "Foot.L_end", "Foot.R_end",
                              "Head_end", "Palm.L", "Palm.R")));
  // The Robot ("RobotArmature"): the same core names; its hand has three palms (Palm1..3), the
  // middle one is the wrist point.
  v.push_back(make("quaternius-robot", UpAxis::kAuto,
                   quaternius("LowerLeg.L_end", "LowerLeg.R_end", "Foot.L_end", "Foot.R_end",
                              "Head_end", "Palm2.L", "Palm2.R")));
  // The Cowboy ("CowBoyArmature"): no foot bone (only the FootIK helpers, ignored), so the
  // SMPL feet follow the shins; the head top is HeadTop_end.
  v.push_back(make(
      "quaternius-cowboy", UpAxis::kAuto,
      quaternius("LowerLeg.L_end", "LowerLeg.R_end", "", "", "HeadTop_end", "Palm.L", "Palm.R")));
  // KayKit Adventurers "Rig_Medium" (glTF): no neck bone (the head joint is the neck point)
  // and no collars; handslot.* are weapon slots.
  v.push_back(make(
      "kaykit", UpAxis::kAuto,
      {"hips",       "upperleg.l", "upperleg.r", "lowerleg.l", "lowerleg.r",
       "foot.l",     "foot.r",     "toes.l",     "toes.r",     {"hips", "spine", "chest", "head"},
       "head",       "",           "",           "",           "",
       "upperarm.l", "upperarm.r", "lowerarm.l", "lowerarm.r", "wrist.l",
       "wrist.r",    "hand.l",     "hand.r"}));
  // DeepMimic humanoid3d (data/deepmimic_source.h names its joints and the points it adds:
  // toes, wrists, head and head top from the character's body shapes).
  v.push_back(make("deepmimic", UpAxis::kAuto,
                   {"root",
                    "left_hip",
                    "right_hip",
                    "left_knee",
                    "right_knee",
                    "left_ankle",
                    "right_ankle",
                    "left_toe",
                    "right_toe",
                    {"root", "chest", "neck"},
                    "neck",
                    "head",
                    "head_top",
                    "",
                    "",
                    "left_shoulder",
                    "right_shoulder",
                    "left_elbow",
                    "right_elbow",
                    "left_wrist",
                    "right_wrist",
                    "",
                    ""}));
  // Mixamo-style names (AnimatedDrawings fair1/*.bvh; Z-up files among them).
  v.push_back(make("mixamo", UpAxis::kAuto,
                   {"Hips",
                    "LeftUpLeg",
                    "RightUpLeg",
                    "LeftLeg",
                    "RightLeg",
                    "LeftFoot",
                    "RightFoot",
                    "LeftToeBase",
                    "RightToeBase",
                    {"Hips", "Spine", "Spine1", "Spine2", "Spine3", "Neck"},
                    "Neck",
                    "Head",
                    "",
                    "LeftShoulder",
                    "RightShoulder",
                    "LeftArm",
                    "RightArm",
                    "LeftForeArm",
                    "RightForeArm",
                    "LeftHand",
                    "RightHand",
                    "LeftHandEnd",
                    "RightHandEnd"}));
  // CMU subject 135 as FBX (keijiro/CMUMocap): Mecanim-style "Neo_" names, no end points.
  v.push_back(make("cmu-neo", UpAxis::kAuto,
                   {"Neo_Hips",
                    "Neo_LeftUpLeg",
                    "Neo_RightUpLeg",
                    "Neo_LeftLeg",
                    "Neo_RightLeg",
                    "Neo_LeftFoot",
                    "Neo_RightFoot",
                    "Neo_LeftToeBase",
                    "Neo_RightToeBase",
                    {"Neo_Hips", "Neo_Spine", "Neo_Spine1", "Neo_Spine2", "Neo_Neck"},
                    "Neo_Neck",
                    "Neo_Head",
                    "",
                    "Neo_LeftShoulder",
                    "Neo_RightShoulder",
                    "Neo_LeftArm",
                    "Neo_RightArm",
                    "Neo_LeftForeArm",
                    "Neo_RightForeArm",
                    "Neo_LeftHand",
                    "Neo_RightHand",
                    "",
                    ""}));
  return v;
}

const std::vector<RetargetTable>& tables() {
  static const std::vector<RetargetTable> t = build_tables();
  return t;
}

}  // namespace

const RetargetTable& retarget_table(const std::string& name) {
  for (const auto& t : tables())
    if (t.name == name) return t;
  std::string known;
  for (const auto& t : tables()) known += (known.empty() ? "" : ", ") + t.name;
  throw_invalid("unknown retarget table '" + name + "' (known: " + known + ")");
}

std::vector<std::string> retarget_table_names() {
  std::vector<std::string> v;
  for (const auto& t : tables()) v.push_back(t.name);
  return v;
}

const RetargetTable* detect_retarget_table(const std::vector<std::string>& joint_names) {
  auto has = [&](const std::string& n) {
    return std::find(joint_names.begin(), joint_names.end(), n) != joint_names.end();
  };
  for (const auto& t : tables()) {
    bool ok = true;
    for (const auto& target : t.joints)
      for (const auto& n : target.chain) ok = ok && has(n);
    for (const auto& n : t.head_top.chain) ok = ok && has(n);
    if (ok) return &t;
  }
  return nullptr;
}

}  // namespace stmc::data
