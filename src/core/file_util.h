// Whole-file reads and atomic writes: a reader never sees a half-written output, and a failed
// (or killed) write leaves nothing behind. Outputs are staged in an unnamed temporary file in
// the target's folder (O_TMPFILE; where the file system lacks it, a mkstemp name created with
// O_EXCL), flushed, then linked under a fresh name and renamed over the target: no existing
// path (a planted symlink included) is ever opened for writing, and `kill -9` before the rename
// leaves no file at all.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace stmc::core {

// The largest input file read_file takes unless told otherwise (the converted CLIP model file,
// the largest input we write, is about 235 MB).
inline constexpr uint64_t kMaxInputFileBytes = uint64_t(2) << 30;  // 2 GiB

// Reads the file as bytes. Error(kInvalidInput) naming the path when it does not exist, is a
// folder or is larger than `max_bytes` (the message names the limit and `what`, e.g. "a BVH
// file"); Error(kIo) when reading fails.
std::string read_file(const std::string& path, uint64_t max_bytes = kMaxInputFileBytes,
                      const char* what = "an input file");

// A file being written: its bytes go to an unnamed temporary file in the target's folder;
// commit() puts it at `path` (atomically replacing what was there). Destroyed without
// commit(), it leaves nothing behind.
class StagedFile {
 public:
  explicit StagedFile(const std::string& path);
  ~StagedFile();
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;

  std::ostream& stream();
  // Flushes the bytes to disk (fsync); commit() does it when not done.
  void sync();
  // Flushes (fsync) and renames into place. Error(kIo) naming the path on failure (the
  // temporary is removed).
  void commit();
  const std::string& path() const { return path_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
};

// Writes via a StagedFile. `write` fills the stream; if it throws, nothing is left behind and
// the error is re-thrown.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);
void write_file_atomic(const std::string& path, const std::string& bytes);
// Several files, all or nothing against errors and as far as possible against kill -9: every
// file is staged in full before the first one is renamed into place. If a rename fails, the
// files already renamed by this call are removed.
void write_files_atomic(const std::vector<std::string>& paths,
                        const std::vector<std::string>& contents);

// Lower-cased extension without the dot ("bvh" for "a/b.BVH"); empty when there is none.
std::string file_extension(const std::string& path);

}  // namespace stmc::core
