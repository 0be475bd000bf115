// BVH (io/bvh_reader.cpp): parse, the world positions of every frame, and the SMPL motion
// reader on top (io/bvh_motion.cpp).
#include "fuzz_support.h"
#include "io/bvh_motion.h"
#include "io/bvh_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string s = stmc::fuzz::input(data, size);
  stmc::fuzz::expect_clean([&] {
    const stmc::io::Bvh bvh = stmc::io::parse_bvh(s, "fuzz.bvh");
    (void)stmc::io::bvh_world_positions(bvh);
    stmc::fuzz::expect_clean([&] { (void)stmc::io::motion_from_smpl_bvh(bvh, "fuzz.bvh"); });
  });
  return 0;
}
