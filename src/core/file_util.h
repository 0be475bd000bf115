// Whole-file reads and atomic writes: a reader never sees a half-written output, and a failed
// write leaves nothing behind (write to PATH.tmp.PID, fsync, rename).
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace stmc::core {

// Reads the file as bytes; throws Error(kIo) naming the path.
std::string read_file(const std::string& path);

// Writes via a temporary file in the same folder and renames it over `path`.
// `write` fills the stream; if it throws, the temporary file is removed and the error re-thrown.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);
void write_file_atomic(const std::string& path, const std::string& bytes);

// Lower-cased extension without the dot ("bvh" for "a/b.BVH"); empty when there is none.
std::string file_extension(const std::string& path);

}  // namespace stmc::core
