// The reference text format (timeline_text_format.cpp) and validation of what it reads.
#include "fuzz_support.h"
#include "stmc/timeline.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string s = stmc::fuzz::input(data, size);
  stmc::fuzz::expect_clean([&] {
    for (const auto& tl : stmc::parse_timelines(s, "fuzz.txt", stmc::TimelineFormat::kText)) {
      stmc::fuzz::expect_clean([&] { stmc::validate_timeline(tl); });
    }
  });
  return 0;
}
