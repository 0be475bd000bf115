#include "core/file_util.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>

#include "stmc/error.h"

namespace stmc::core {

namespace {

std::string errno_text() {
  return std::strerror(errno);
}

std::string human_bytes(uint64_t n) {
  char buf[64];
  if (n >= (uint64_t(1) << 30) && n % (uint64_t(1) << 30) == 0) {
    std::snprintf(buf, sizeof buf, "%llu GiB", static_cast<unsigned long long>(n >> 30));
  } else if (n >= (uint64_t(1) << 20) && n % (uint64_t(1) << 20) == 0) {
    std::snprintf(buf, sizeof buf, "%llu MiB", static_cast<unsigned long long>(n >> 20));
  } else {
    std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(n));
  }
  return buf;
}

// Closes the descriptor on every path out.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// A stream buffer writing to a file descriptor; remembers the first failure.
class FdBuf : public std::streambuf {
 public:
  explicit FdBuf(int fd) : fd_(fd) { setp(buf_, buf_ + sizeof buf_); }
  bool failed() const { return failed_; }
  int error() const { return errno_; }
  bool flush_all() { return drain() && !failed_; }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (n >= static_cast<std::streamsize>(sizeof buf_)) {
      if (!drain() || !write_all(s, static_cast<size_t>(n))) return 0;
      return n;
    }
    return std::streambuf::xsputn(s, n);
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  bool drain() {
    const size_t n = static_cast<size_t>(pptr() - pbase());
    const bool ok = write_all(pbase(), n);
    setp(buf_, buf_ + sizeof buf_);
    return ok;
  }
  bool write_all(const char* p, size_t n) {
    if (failed_) return false;
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        failed_ = true;
        errno_ = errno;
        return false;
      }
      p += w;
      n -= static_cast<size_t>(w);
    }
    return true;
  }
  int fd_;
  bool failed_ = false;
  int errno_ = 0;
  char buf_[1 << 16];
};

std::string folder_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string base_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// A name for the temporary beside the target that no one is likely to have: a dot file with
// the process id and 48 random bits.
std::string temp_name(const std::string& path) {
  static thread_local std::mt19937_64 rng(std::random_device{}() ^
                                          (static_cast<uint64_t>(::getpid()) << 32));
  char suffix[48];
  std::snprintf(suffix, sizeof suffix, ".stmc-%d-%012llx", static_cast<int>(::getpid()),
                static_cast<unsigned long long>(rng() & 0xffffffffffffULL));
  const std::string folder = folder_of(path);
  return (folder == "." && path.find('/') == std::string::npos ? std::string() : folder + "/") +
         "." + base_of(path) + suffix;
}

}  // namespace

std::string read_file(const std::string& path, uint64_t max_bytes, const char* what) {
  Fd f;
  f.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (f.fd < 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw_invalid(path + ": no such file");
    if (errno == EACCES) throw_invalid(path + ": cannot open for reading (permission denied)");
    throw_io(path + ": cannot open for reading (" + errno_text() + ")");
  }
  struct stat st;
  if (::fstat(f.fd, &st) != 0) throw_io(path + ": cannot read (" + errno_text() + ")");
  if (S_ISDIR(st.st_mode)) throw_invalid(path + ": is a folder, not a file");
  if (S_ISREG(st.st_mode) && static_cast<uint64_t>(st.st_size) > max_bytes)
    throw_invalid(path + ": " + std::to_string(st.st_size) + " bytes, more than the " +
                  human_bytes(max_bytes) + " allowed for " + what + " (docs/reliability.md)");
  std::string out;
  if (S_ISREG(st.st_mode)) out.reserve(static_cast<size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw_io(path + ": read failed (" + errno_text() + ")");
    }
    if (n == 0) break;
    if (out.size() + static_cast<size_t>(n) > max_bytes)  // a pipe or a growing file
      throw_invalid(path + ": more than the " + human_bytes(max_bytes) + " allowed for " + what +
                    " (docs/reliability.md)");
    out.append(buf, static_cast<size_t>(n));
  }
  return out;
}

struct StagedFile::Impl {
  int fd = -1;
  std::string named;  // the mkstemp fallback's name; empty for an O_TMPFILE file
  std::unique_ptr<FdBuf> buf;
  std::unique_ptr<std::ostream> stream;
  bool done = false;
  bool synced = false;
  ~Impl() {
    if (fd >= 0) ::close(fd);
    if (!done && !named.empty()) ::unlink(named.c_str());
  }
};

StagedFile::StagedFile(const std::string& path) : impl_(std::make_unique<Impl>()), path_(path) {
  const std::string folder = folder_of(path);
  impl_->fd = ::open(folder.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
  if (impl_->fd < 0) {
    if (errno == ENOENT || errno == ENOTDIR || errno == EACCES || errno == EROFS)
      throw_io(path + ": cannot open for writing (" + errno_text() + ")");
    // No O_TMPFILE here (some file systems): a fresh name, created exclusively.
    std::string tmpl = temp_name(path) + "XXXXXX";
    impl_->fd = ::mkostemp(tmpl.data(), O_CLOEXEC);
    if (impl_->fd < 0) throw_io(path + ": cannot open for writing (" + errno_text() + ")");
    impl_->named = tmpl;
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ::fchmod(impl_->fd, 0666 & ~mask);
  }
  impl_->buf = std::make_unique<FdBuf>(impl_->fd);
  impl_->stream = std::make_unique<std::ostream>(impl_->buf.get());
}

StagedFile::~StagedFile() = default;

std::ostream& StagedFile::stream() {
  return *impl_->stream;
}

void StagedFile::sync() {
  Impl& m = *impl_;
  if (m.synced) return;
  m.stream->flush();
  if (!m.buf->flush_all() || !*m.stream) {
    errno = m.buf->error();
    throw_io(path_ + ": write failed (" + (errno ? errno_text() : "stream error") + ")");
  }
  if (::fsync(m.fd) != 0) throw_io(path_ + ": write failed (" + errno_text() + ")");
  m.synced = true;
}

void StagedFile::commit() {
  Impl& m = *impl_;
  if (m.done) throw_internal(path_ + ": StagedFile committed twice");
  sync();
  std::string tmp = m.named;
  if (tmp.empty()) {
    // Give the unnamed file a fresh name: linkat never replaces an existing path, so a link
    // planted there is not followed; retry on the (unlikely) clash.
    const std::string proc = "/proc/self/fd/" + std::to_string(m.fd);
    for (int attempt = 0;; ++attempt) {
      tmp = temp_name(path_);
      if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, tmp.c_str(), AT_SYMLINK_FOLLOW) == 0) break;
      if (errno == ENOENT &&
          ::linkat(m.fd, "", AT_FDCWD, tmp.c_str(), AT_EMPTY_PATH) == 0)  // no /proc
        break;
      if (errno != EEXIST || attempt > 16)
        throw_io(path_ + ": cannot create the file (" + errno_text() + ")");
    }
  }
  if (::rename(tmp.c_str(), path_.c_str()) != 0) {
    const std::string why = errno_text();
    ::unlink(tmp.c_str());
    m.done = true;
    throw_io(path_ + ": cannot rename the temporary file into place (" + why + ")");
  }
  m.done = true;
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  StagedFile f(path);
  write(f.stream());
  f.commit();
}

void write_file_atomic(const std::string& path, const std::string& bytes) {
  write_file_atomic(path, [&](std::ostream& out) { out.write(bytes.data(), bytes.size()); });
}

void write_files_atomic(const std::vector<std::string>& paths,
                        const std::vector<std::string>& contents) {
  if (paths.size() != contents.size()) throw_internal("write_files_atomic: sizes differ");
  std::vector<std::unique_ptr<StagedFile>> staged;
  for (size_t i = 0; i < paths.size(); ++i) {
    staged.push_back(std::make_unique<StagedFile>(paths[i]));
    staged.back()->stream().write(contents[i].data(),
                                  static_cast<std::streamsize>(contents[i].size()));
  }
  // Everything written: the flushes first (the slow part), then the renames back to back.
  for (auto& f : staged) f->sync();
  size_t committed = 0;
  try {
    for (; committed < staged.size(); ++committed) staged[committed]->commit();
  } catch (...) {
    for (size_t k = 0; k < committed; ++k) std::remove(paths[k].c_str());
    throw;
  }
}

std::string file_extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace stmc::core
