// Which of the 205 smplrifke features belong to each body part (spec §6, reference
// src/bptools.py BP_INDEXES["smplrifke"] = _split_by_body_parts_smplrifke). The STMC sampler
// stitches crops per body part through these indices.
//
// The table is derived from the joint -> body part mapping (MAPPING), not copied: for each
// part, the 6D slots of its rotated joints (SMPL joints 0..21, ascending), then the local
// positions of its joints 1..23 (ascending), then, for the part holding the pelvis (legs), the
// root features [0, 1, 2, 3]. This is the reference's array order. The five lists partition
// 0..204: left arm 39, right arm 39, legs 82, head 18, spine 27.
#pragma once

#include <array>
#include <vector>

#include "stmc/body_parts.h"
#include "stmc/motion.h"

namespace stmc::motion {

// The body part of each of the 24 SMPL joints (reference MAPPING, spec §6 table).
const std::array<BodyPart, kNumJoints>& joint_body_parts();

// Feature indices of one body part, in the reference's order (see above).
const std::vector<int>& body_part_feature_indices(BodyPart part);

// The union of the indices of the parts in `parts`, ascending (for masks over a set).
std::vector<int> body_part_set_feature_indices(BodyPartSet parts);

}  // namespace stmc::motion
