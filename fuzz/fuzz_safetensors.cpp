// safetensors (io/safetensors.cpp): what reads is written and reads back the same.
#include "fuzz_support.h"
#include "io/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string s = stmc::fuzz::input(data, size);
  stmc::io::SafeTensors st;
  try {
    st = stmc::io::SafeTensors::parse(s, "fuzz.safetensors");
  } catch (const stmc::Error&) {
    return 0;
  }
  stmc::fuzz::expect_clean([&] {  // a metadata key "format"-like clash is an Error, not a crash
    const auto back = stmc::io::SafeTensors::parse(st.serialize(), "back.safetensors");
    if (back.names() != st.names()) __builtin_trap();
    for (const auto& n : st.names())
      if (back.get(n).bytes != st.get(n).bytes) __builtin_trap();
  });
  return 0;
}
