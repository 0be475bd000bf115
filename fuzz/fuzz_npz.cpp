// .npz and .npy (io/npz.cpp, io/npy.cpp, io/zip_util.cpp) and the AMASS motion reader
// (io/amass_npz.cpp). An input starting with the .npy magic is read as one array.
#include <cstring>

#include "fuzz_support.h"
#include "io/amass_npz.h"
#include "io/npy.h"
#include "io/npz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string s = stmc::fuzz::input(data, size);
  stmc::fuzz::expect_clean([&] {
    if (s.size() >= 6 && std::memcmp(s.data(), "\x93NUMPY", 6) == 0) {
      (void)stmc::io::npy_parse(s, "fuzz.npy");
      return;
    }
    const stmc::io::Npz npz = stmc::io::Npz::parse(s, "fuzz.npz");
    stmc::fuzz::expect_clean([&] { (void)stmc::io::motion_from_amass_npz(npz, "fuzz.npz"); });
  });
  return 0;
}
