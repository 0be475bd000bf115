#include "io/zip_util.h"

#include <algorithm>

#include "stmc/error.h"

namespace stmc::io {

std::string read_zip_member(zip_t* za, zip_uint64_t index, const std::string& where,
                            uint64_t max_bytes, const std::string& limit) {
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat_index(za, index, 0, &st) != 0)
    throw_format(where + ": cannot be read: " + zip_strerror(za));
  const bool sized = (st.valid & ZIP_STAT_SIZE) != 0;
  const auto too_large = [&] {
    throw_format(where + ": inflates to more than " + limit + " (docs/reliability.md)");
  };
  if (sized && st.size > max_bytes) too_large();
  zip_file_t* f = zip_fopen_index(za, index, 0);
  if (f == nullptr) throw_format(where + ": cannot be opened: " + zip_strerror(za));
  std::string out;
  // Reserve what the header declares, but never more than the limit (it may lie).
  if (sized) out.reserve(static_cast<size_t>(std::min<uint64_t>(st.size, max_bytes)));
  std::string error;
  char buf[1 << 16];
  for (;;) {
    const zip_int64_t got = zip_fread(f, buf, sizeof buf);
    if (got < 0) {
      error = zip_file_strerror(f);
      break;
    }
    if (got == 0) break;
    if (out.size() + static_cast<uint64_t>(got) > max_bytes) {
      zip_fclose(f);
      too_large();
    }
    out.append(buf, static_cast<size_t>(got));
    if (sized && out.size() > st.size) {
      error = "its data is longer than its declared size";
      break;
    }
  }
  zip_fclose(f);
  if (!error.empty()) throw_format(where + ": corrupt or truncated: " + error);
  if (sized && out.size() != st.size)
    throw_format(where + ": corrupt or truncated: " + std::to_string(out.size()) +
                 " bytes where its header declares " + std::to_string(st.size));
  return out;
}

}  // namespace stmc::io
