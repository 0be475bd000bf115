// The JSON timeline format (timeline_json_format.cpp, core/json_input.cpp), validation, and
// the writer: a timeline that validates is written and read back.
#include "fuzz_support.h"
#include "stmc/timeline.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string s = stmc::fuzz::input(data, size);
  stmc::fuzz::expect_clean([&] {
    const auto tls = stmc::parse_timelines(s, "fuzz.json", stmc::TimelineFormat::kJson);
    for (const auto& tl : tls) {
      bool valid = true;
      try {
        stmc::validate_timeline(tl);
      } catch (const stmc::Error&) {
        valid = false;
      }
      if (!valid) continue;
      const auto back = stmc::parse_timelines(stmc::write_timelines_json({tl}), "back.json",
                                              stmc::TimelineFormat::kJson);
      if (back.size() != 1 || back[0].intervals.size() != tl.intervals.size()) __builtin_trap();
    }
  });
  return 0;
}
