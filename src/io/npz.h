// NumPy .npz archives: a zip (libzip) of NAME.npy members, as numpy.savez (stored) or
// numpy.savez_compressed (deflate) write them. Member order is kept.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "io/npy.h"

namespace stmc::io {

// Bounds of the reader (docs/reliability.md): all members inflated together, and their number.
// A 10-minute AMASS sequence at 120 fps holds about 90 MB of poses.
inline constexpr uint64_t kMaxNpzBytes = uint64_t(256) << 20;  // 256 MiB
inline constexpr size_t kMaxNpzMembers = 1000;

class Npz {
 public:
  // Errors name the archive and member: Error(kFormat) for a broken zip or .npy.
  static Npz parse(const std::string& bytes, const std::string& label = "<memory>");
  static Npz load(const std::string& path);

  bool has(const std::string& name) const;
  // Throws Error(kFormat) naming the archive and the missing array.
  const NpyArray& get(const std::string& name) const;
  std::vector<std::string> names() const;
  void add(const std::string& name, NpyArray a);  // replaces an array of the same name

  // deflate: numpy.savez_compressed-style members; otherwise stored (numpy.savez).
  std::string serialize(bool deflate = true) const;
  void save(const std::string& path, bool deflate = true) const;  // atomic

 private:
  std::string label_ = "<memory>";
  std::vector<std::pair<std::string, NpyArray>> arrays_;
};

}  // namespace stmc::io
