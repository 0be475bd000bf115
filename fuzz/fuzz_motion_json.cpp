// Motion JSON (io/motion_json.cpp): whatever reads is written, and what is written reads back
// (issue 21, defect 11: 1e308 was written as null).
#include "fuzz_support.h"
#include "io/motion_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string s = stmc::fuzz::input(data, size);
  stmc::Motion m;
  try {
    m = stmc::io::parse_motion_json(s, "fuzz.json");
  } catch (const stmc::Error&) {
    return 0;
  }
  const std::string out = stmc::io::write_motion_json(m);  // must not throw
  const stmc::Motion back = stmc::io::parse_motion_json(out, "written.json");
  if (back.n_frames != m.n_frames) __builtin_trap();
  return 0;
}
