#include "io/npz.h"

#include <zip.h>

#include <memory>

#include "core/file_util.h"
#include "core/json_input.h"
#include "io/zip_util.h"
#include "stmc/error.h"

namespace stmc::io {

namespace {
// 1980-01-01 00:00 local time would depend on the time zone; 315532800 is 1980-01-01 UTC.
constexpr time_t kFixedMtime = 315532800;
}  // namespace

namespace {

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct SourceFreer {
  void operator()(zip_source_t* s) const { zip_source_free(s); }
};

std::string zip_message(zip_error_t* e) {
  return zip_error_strerror(e);
}

}  // namespace

Npz Npz::parse(const std::string& bytes, const std::string& label) {
  Npz out;
  out.label_ = label;
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* src = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &err);
  if (src == nullptr) throw_internal(label + ": zip: " + zip_message(&err));
  zip_t* za = zip_open_from_source(src, ZIP_RDONLY, &err);
  if (za == nullptr) {
    zip_source_free(src);
    const std::string msg = zip_message(&err);
    zip_error_fini(&err);
    throw_format(label + ": not an .npz (zip) archive: " + msg);
  }
  std::unique_ptr<zip_t, ZipCloser> guard(za);  // discarding the archive frees the source
  const zip_int64_t n = zip_get_num_entries(za, 0);
  if (n > static_cast<zip_int64_t>(kMaxNpzMembers))
    throw_format(label + ": " + std::to_string(n) + " members, more than the " +
                 std::to_string(kMaxNpzMembers) + " allowed in an .npz");
  uint64_t total = 0;  // inflated bytes so far: bounded over all members
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(za, static_cast<zip_uint64_t>(i), 0, &st) != 0 ||
        !(st.valid & ZIP_STAT_NAME))
      throw_format(label + ": zip entry " + std::to_string(i) +
                   " cannot be read: " + zip_strerror(za));
    std::string name = st.name;
    if (!name.empty() && name.back() == '/') continue;  // a folder entry
    const std::string data =
        read_zip_member(za, static_cast<zip_uint64_t>(i),
                        label + ": member '" + core::excerpt(name, 100) + "'", kMaxNpzBytes - total,
                        "the " + std::to_string(kMaxNpzBytes >> 20) +
                            " MiB allowed for all the arrays of one .npz");
    total += data.size();
    const std::string member_label = label + ":" + name;
    if (name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0)
      name.resize(name.size() - 4);
    out.add(name, npy_parse(data, member_label));
  }
  return out;
}

Npz Npz::load(const std::string& path) {
  return parse(core::read_file(path, kMaxNpzBytes, "an .npz file"), path);
}

bool Npz::has(const std::string& name) const {
  for (const auto& [n, a] : arrays_)
    if (n == name) return true;
  return false;
}

const NpyArray& Npz::get(const std::string& name) const {
  for (const auto& [n, a] : arrays_)
    if (n == name) return a;
  throw_format(label_ + ": no array '" + name + "' in the .npz");
}

std::vector<std::string> Npz::names() const {
  std::vector<std::string> out;
  for (const auto& [n, a] : arrays_) out.push_back(n);
  return out;
}

void Npz::add(const std::string& name, NpyArray a) {
  for (auto& [n, old] : arrays_)
    if (n == name) {
      old = std::move(a);
      return;
    }
  arrays_.emplace_back(name, std::move(a));
}

std::string Npz::serialize(bool deflate) const {
  zip_error_t err;
  zip_error_init(&err);
  std::unique_ptr<zip_source_t, SourceFreer> src(zip_source_buffer_create(nullptr, 0, 0, &err));
  if (!src) throw_internal("npz: zip: " + zip_message(&err));
  zip_source_keep(src.get());  // keep the buffer after zip_close to read the archive back
  zip_t* za = zip_open_from_source(src.get(), ZIP_TRUNCATE, &err);
  if (za == nullptr) {
    const std::string msg = zip_message(&err);
    zip_error_fini(&err);
    throw_internal("npz: zip: " + msg);
  }
  std::unique_ptr<zip_t, ZipCloser> guard(za);
  std::vector<std::string> members;  // the buffers must live until zip_close
  members.reserve(arrays_.size());
  for (const auto& [name, a] : arrays_) {
    members.push_back(npy_serialize(a));
    zip_source_t* m = zip_source_buffer(za, members.back().data(), members.back().size(), 0);
    if (m == nullptr) throw_internal("npz: zip: " + std::string(zip_strerror(za)));
    const zip_int64_t idx = zip_file_add(za, (name + ".npy").c_str(), m, ZIP_FL_ENC_UTF_8);
    if (idx < 0) {
      zip_source_free(m);
      throw_internal("npz: zip: cannot add '" + name + "': " + zip_strerror(za));
    }
    zip_set_file_compression(za, static_cast<zip_uint64_t>(idx),
                             deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
    // A fixed member time (1980-01-01, the zip epoch) so the same arrays give the same bytes:
    // generation with a seed is reproducible down to the file.
    zip_file_set_mtime(za, static_cast<zip_uint64_t>(idx), kFixedMtime, 0);
  }
  if (zip_close(za) != 0) throw_internal("npz: zip: " + std::string(zip_strerror(za)));
  guard.release();  // closed

  zip_source_t* s = src.get();
  if (zip_source_open(s) != 0) throw_internal("npz: zip: cannot read the archive back");
  zip_source_seek(s, 0, SEEK_END);
  const zip_int64_t size = zip_source_tell(s);
  zip_source_seek(s, 0, SEEK_SET);
  std::string out(static_cast<size_t>(std::max<zip_int64_t>(size, 0)), '\0');
  const zip_int64_t got =
      size > 0 ? zip_source_read(s, out.data(), static_cast<zip_uint64_t>(size)) : 0;
  zip_source_close(s);
  if (got != size) throw_internal("npz: zip: short read of the archive");
  return out;
}

void Npz::save(const std::string& path, bool deflate) const {
  core::write_file_atomic(path, serialize(deflate));
}

}  // namespace stmc::io
