// The five body parts of STMC, in the reference's order (BODY_PARTS_LST, spec §1).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace stmc {

enum class BodyPart : int { kLeftArm = 0, kRightArm = 1, kLegs = 2, kHead = 3, kSpine = 4 };
inline constexpr int kNumBodyParts = 5;
inline constexpr std::array<std::string_view, kNumBodyParts> kBodyPartNames = {
    "left arm", "right arm", "legs", "head", "spine"};

// A set of body parts as a bit mask (bit i = BodyPart i).
using BodyPartSet = uint8_t;
inline constexpr BodyPartSet kAllBodyParts = 0x1f;
inline constexpr BodyPartSet body_part_bit(BodyPart p) {
  return static_cast<BodyPartSet>(1u << static_cast<int>(p));
}
inline constexpr bool has_body_part(BodyPartSet s, BodyPart p) {
  return (s & body_part_bit(p)) != 0;
}
inline int count_body_parts(BodyPartSet s) {
  int n = 0;
  for (int i = 0; i < kNumBodyParts; ++i) n += (s >> i) & 1;
  return n;
}

}  // namespace stmc
