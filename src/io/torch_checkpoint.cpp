#include "io/torch_checkpoint.h"

#include <zip.h>
#include <zlib.h>

#include <cstring>
#include <map>
#include <memory>

#include "core/file_util.h"
#include "core/json_input.h"
#include "io/zip_util.h"
#include "stmc/error.h"

namespace stmc::io {

namespace {

using Kind = PickleValue::Kind;

struct StorageType {
  const char* name;  // torch.<name>
  DType dtype;
};
constexpr StorageType kStorageTypes[] = {
    {"FloatStorage", DType::kF32},     {"DoubleStorage", DType::kF64}, {"HalfStorage", DType::kF16},
    {"BFloat16Storage", DType::kBF16}, {"LongStorage", DType::kI64},   {"IntStorage", DType::kI32},
    {"ShortStorage", DType::kI16},     {"CharStorage", DType::kI8},    {"ByteStorage", DType::kU8},
    {"BoolStorage", DType::kBool}};

const char* storage_name(DType d) {
  for (const auto& s : kStorageTypes)
    if (s.dtype == d) return s.name;
  throw_internal("no torch storage type for dtype");
}

// Read-only view of a zip held in memory (libzip).
class ZipReader {
 public:
  ZipReader(const std::string& bytes, const std::string& label) : label_(label) {
    zip_error_t err;
    zip_error_init(&err);
    zip_source_t* src = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &err);
    if (src) za_ = zip_open_from_source(src, ZIP_RDONLY, &err);
    if (!za_) {
      const std::string why = zip_error_strerror(&err);
      if (src) zip_source_free(src);
      zip_error_fini(&err);
      throw_format(label + ": not a readable zip archive (" + why + ")");
    }
    zip_error_fini(&err);
  }
  ~ZipReader() {
    if (za_) zip_discard(za_);
  }
  ZipReader(const ZipReader&) = delete;
  ZipReader& operator=(const ZipReader&) = delete;

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    const zip_int64_t n = zip_get_num_entries(za_, 0);
    for (zip_int64_t i = 0; i < n; ++i) {
      const char* name = zip_get_name(za_, static_cast<zip_uint64_t>(i), 0);
      if (name) out.emplace_back(name);
    }
    return out;
  }
  bool has(const std::string& name) const { return zip_name_locate(za_, name.c_str(), 0) >= 0; }
  // The entry's bytes; at most `max_bytes` are inflated, whatever its header says.
  std::string read(const std::string& name, uint64_t max_bytes = kMaxTorchEntryBytes) const {
    const zip_int64_t idx = zip_name_locate(za_, name.c_str(), 0);
    if (idx < 0) throw_format(label_ + ": the archive has no entry \"" + name + "\"");
    return read_zip_member(
        za_, static_cast<zip_uint64_t>(idx), label_ + ": zip entry \"" + name + "\"", max_bytes,
        "the " + std::to_string(max_bytes >> 20) + " MiB allowed for this entry of a checkpoint");
  }

 private:
  std::string label_;
  zip_t* za_ = nullptr;
};

int64_t as_int(const PickleRef& v, const std::string& what) {
  if (!v || v->kind != Kind::kInt) throw_format(what + " is not an integer");
  return v->i;
}

std::vector<int64_t> as_int_tuple(const PickleRef& v, const std::string& what) {
  if (!v || (v->kind != Kind::kTuple && v->kind != Kind::kList))
    throw_format(what + " is not a tuple of integers");
  std::vector<int64_t> out;
  for (const auto& e : v->items) out.push_back(as_int(e, what));
  return out;
}

std::string shape_str(const std::vector<int64_t>& s) {
  std::string out = "[";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? "," : "") + std::to_string(s[i]);
  return out + "]";
}

}  // namespace

TorchFile read_torch_file(const std::string& path) {
  return parse_torch_file(core::read_file(path), path);
}

namespace {

// `<root>/<pickle_name>` of a torch zip with storages under `<root>/<storage_dir>/<key>`; the
// root is the folder holding data.pkl.
TorchFile parse_torch_zip_pickle(const std::string& bytes, const std::string& label,
                                 const std::string& pickle_name, const std::string& storage_dir) {
  if (!bytes.empty() && static_cast<uint8_t>(bytes[0]) == 0x80)
    throw_format(label +
                 ": legacy PyTorch (< 1.6) serialization is not supported; re-save it with "
                 "torch.save(obj, path) under PyTorch >= 1.6 (zip format)");
  if (bytes.size() < 4 || bytes.compare(0, 2, "PK") != 0)
    throw_format(label + ": not a PyTorch checkpoint (expected a torch.save zip archive)");
  ZipReader zip(bytes, label);
  std::string root;
  bool found = false;
  for (const auto& n : zip.names()) {
    const size_t slash = n.find('/');
    if (slash != std::string::npos && n.compare(slash, std::string::npos, "/data.pkl") == 0) {
      root = n.substr(0, slash + 1);
      found = true;
      break;
    }
  }
  if (!found)
    throw_format(label + ": zip archive without <root>/data.pkl: not a torch.save checkpoint");
  if (zip.has(root + "byteorder")) {
    const std::string order = zip.read(root + "byteorder");
    if (order.rfind("little", 0) != 0)
      throw_format(label + ": checkpoint byte order is \"" + order +
                   "\"; only little-endian checkpoints are supported");
  }

  TorchFile out;
  out.label = label;
  std::map<std::string, int64_t> by_key;
  auto load = [&](const PickleRef& pid) -> PickleRef {
    // ('storage', torch.XStorage, key, location, numel)
    if (pid->kind != Kind::kTuple || pid->items.size() < 5 ||
        pid->items[0]->kind != Kind::kString || pid->items[0]->s != "storage")
      throw_format(label + ": unsupported persistent id in data.pkl (expected a storage)");
    const auto& type = pid->items[1];
    const auto& key = pid->items[2];
    if (key->kind != Kind::kString) throw_format(label + ": storage key is not a string");
    auto it = by_key.find(key->s);
    if (it == by_key.end()) {
      TensorData st;
      bool known = false;
      for (const auto& s : kStorageTypes)
        if (type->is_global((std::string("torch.") + s.name).c_str())) {
          st.dtype = s.dtype;
          known = true;
        }
      if (!known)
        throw_format(label + ": storage " + key->s + " has unsupported type " + type->kind_name());
      const int64_t numel = as_int(pid->items[4], label + ": storage numel");
      st.bytes = zip.read(root + storage_dir + "/" + key->s);
      if (numel < 0 || static_cast<uint64_t>(numel) > st.bytes.size() / dtype_size(st.dtype))
        throw_format(label + ": storage " + storage_dir + "/" + key->s + " holds " +
                     std::to_string(st.bytes.size()) + " bytes, fewer than its " +
                     std::to_string(numel) + " elements need");
      st.shape = {numel};
      st.bytes.resize(static_cast<size_t>(numel) * dtype_size(st.dtype));
      it = by_key.emplace(key->s, static_cast<int64_t>(out.storages.size())).first;
      out.storages.push_back(std::move(st));
    }
    auto v = std::make_shared<PickleValue>();
    v->kind = Kind::kOpaque;
    v->i = it->second;
    return v;
  };
  const std::string entry = root + pickle_name;
  if (!zip.has(entry)) throw_format(label + ": zip archive without " + entry);
  out.root = unpickle(zip.read(entry, kMaxPickleBytes), load, label + " (" + pickle_name + ")");
  return out;
}

}  // namespace

TorchFile parse_torch_file(const std::string& bytes, const std::string& label) {
  return parse_torch_zip_pickle(bytes, label, "data.pkl", "data");
}

TorchFile parse_torch_pickle(const std::string& bytes, const std::string& label,
                             const std::string& pickle_name, const std::string& storage_dir) {
  return parse_torch_zip_pickle(bytes, label, pickle_name, storage_dir);
}

std::vector<std::string> zip_entry_names(const std::string& zip_bytes, const std::string& label) {
  return ZipReader(zip_bytes, label).names();
}

std::optional<std::string> zip_read_entry(const std::string& zip_bytes, const std::string& name,
                                          const std::string& label) {
  ZipReader zip(zip_bytes, label);
  if (!zip.has(name)) return std::nullopt;
  return zip.read(name);
}

bool torch_value_is_tensor(const PickleValue& v) {
  if (v.kind != Kind::kObject || !v.callable) return false;
  return v.callable->is_global("torch._utils._rebuild_tensor_v2") ||
         v.callable->is_global("torch._utils._rebuild_tensor") ||
         v.callable->is_global("torch._utils._rebuild_parameter");
}

TensorData torch_value_to_tensor(const TorchFile& f, const PickleValue& v,
                                 const std::string& what) {
  const std::string where = f.label + ": tensor \"" + what + "\"";
  if (!torch_value_is_tensor(v)) throw_format(where + " is not a tensor (" + v.kind_name() + ")");
  if (v.callable->is_global("torch._utils._rebuild_parameter")) {
    if (v.items.empty()) throw_format(where + ": parameter without data");
    return torch_value_to_tensor(f, *v.items[0], what);
  }
  if (v.items.size() < 4) throw_format(where + ": rebuild call has too few arguments");
  const auto& st_ref = v.items[0];
  if (st_ref->kind != Kind::kOpaque || st_ref->i < 0 ||
      st_ref->i >= static_cast<int64_t>(f.storages.size()))
    throw_format(where + ": storage argument is not a saved storage");
  const TensorData& st = f.storages[static_cast<size_t>(st_ref->i)];
  const int64_t offset = as_int(v.items[1], where + " storage offset");
  const auto size = as_int_tuple(v.items[2], where + " size");
  const auto stride = as_int_tuple(v.items[3], where + " stride");
  if (size.size() != stride.size()) throw_format(where + ": size and stride differ in rank");

  TensorData t;
  t.dtype = st.dtype;
  t.shape = size;
  const size_t es = dtype_size(st.dtype);
  if (size.size() > kMaxTensorRank)
    throw_format(where + ": rank " + std::to_string(size.size()) + " exceeds " +
                 std::to_string(kMaxTensorRank));
  const auto bad_view = [&] {
    throw_format(where + ": size " + shape_str(size) + ", stride " + shape_str(stride) +
                 " and offset " + std::to_string(offset) + " exceed its storage of " +
                 std::to_string(st.numel()) + " elements");
  };
  // Bounds, in overflow-checked arithmetic: the element count, and the lowest and highest
  // element touched, must lie inside the storage.
  int64_t n = 1;
  bool empty = false;
  for (size_t d = 0; d < size.size(); ++d) {
    if (size[d] < 0) throw_format(where + ": negative size " + shape_str(size));
    empty |= size[d] == 0;
  }
  if (offset < 0) bad_view();
  int64_t hi = offset, lo = offset;
  if (!empty) {
    for (size_t d = 0; d < size.size(); ++d) {
      int64_t reach = 0;
      if (__builtin_mul_overflow(n, size[d], &n) ||
          __builtin_mul_overflow(stride[d], size[d] - 1, &reach) ||
          __builtin_add_overflow(stride[d] >= 0 ? hi : lo, reach, stride[d] >= 0 ? &hi : &lo))
        bad_view();
    }
    if (lo < 0 || hi >= st.numel()) bad_view();
    // A view may repeat elements (stride 0); its copy stays near the storage's size.
    if (n > st.numel() && static_cast<uint64_t>(n) * es > (uint64_t(64) << 20))
      throw_format(where + ": size " + shape_str(size) + " repeats its storage of " +
                   std::to_string(st.numel()) + " elements beyond the 64 MiB allowed for a view");
  } else {
    n = 0;
    if (offset > st.numel()) bad_view();
  }
  t.bytes.resize(static_cast<size_t>(n) * es);
  if (n == 0) return t;
  // Contiguous fast path, else an odometer walk over the strides.
  bool contiguous = true;
  int64_t expect = 1;
  for (size_t d = size.size(); d-- > 0;) {
    if (size[d] != 1 && stride[d] != expect) contiguous = false;
    expect *= size[d];
  }
  if (contiguous) {
    std::memcpy(t.bytes.data(), st.bytes.data() + offset * es, t.bytes.size());
    return t;
  }
  std::vector<int64_t> idx(size.size(), 0);
  int64_t src = offset;
  for (int64_t e = 0; e < n; ++e) {
    std::memcpy(t.bytes.data() + e * es, st.bytes.data() + src * es, es);
    for (size_t d = size.size(); d-- > 0;) {
      if (++idx[d] < size[d]) {
        src += stride[d];
        break;
      }
      src -= stride[d] * (size[d] - 1);
      idx[d] = 0;
    }
  }
  return t;
}

SafeTensors torch_state_dict(const TorchFile& f) {
  const PickleRef& root = f.root;
  if (root->kind != Kind::kDict)
    throw_format(f.label + ": the checkpoint holds a " + root->kind_name() +
                 ", not a state dict (dict of tensors)");
  const PickleValue* sd = root.get();
  bool any_tensor = false;
  for (const auto& kv : root->dict) any_tensor |= torch_value_is_tensor(*kv.second);
  if (!any_tensor) {
    const PickleRef inner = root->find("state_dict");
    if (!inner || inner->kind != Kind::kDict)
      throw_format(f.label +
                   ": no tensors at the top level and no \"state_dict\" entry: not a "
                   "state dict or Lightning checkpoint");
    sd = inner.get();
  }
  SafeTensors out;
  for (const auto& [k, v] : sd->dict) {
    // A call of anything but a tensor rebuild is code the checkpoint runs when Python loads
    // it (posix.system, builtins.eval, ...): never run here, and not silently skipped either.
    if ((v->kind == Kind::kObject || v->kind == Kind::kGlobal) && !torch_value_is_tensor(*v)) {
      const std::string callee =
          v->kind == Kind::kGlobal ? v->s : (v->callable ? v->callable->s : std::string("?"));
      throw_format(f.label + ": state dict entry \"" +
                   (k->kind == Kind::kString ? core::excerpt(k->s, 100) : k->kind_name()) +
                   "\" is " + (v->kind == Kind::kGlobal ? "a reference to " : "a call of ") +
                   core::excerpt(callee, 100) +
                   ", not a tensor: code that Python would run when loading the file; refusing "
                   "the checkpoint (re-save only the tensors: torch.save(model.state_dict()))");
    }
    if (k->kind != Kind::kString || !torch_value_is_tensor(*v)) continue;
    if (out.has(k->s)) throw_format(f.label + ": state dict repeats key \"" + k->s + "\"");
    out.add(k->s, torch_value_to_tensor(f, *v, k->s));
  }
  if (out.names().empty()) throw_format(f.label + ": the state dict holds no tensors");
  return out;
}

SafeTensors read_torch_state_dict(const std::string& path) {
  return torch_state_dict(read_torch_file(path));
}

TensorData read_torch_tensor(const std::string& path) {
  const TorchFile f = read_torch_file(path);
  if (!torch_value_is_tensor(*f.root))
    throw_format(path + ": expected a file holding one tensor (torch.save(tensor)), found a " +
                 f.root->kind_name());
  return torch_value_to_tensor(f, *f.root, "<root>");
}

// ----------------------------------------------------------------------------------------------
// Writing

namespace {

// Emits protocol-2 opcodes like CPython's pickler does for torch.save (no memo needed).
class PickleWriter {
 public:
  void proto() { out_ += "\x80\x02"; }
  void op(char c) { out_ += c; }
  void mark() { op('('); }
  void global(const std::string& module, const std::string& name) {
    op('c');
    out_ += module + "\n" + name + "\n";
  }
  void str(const std::string& s) {
    op('X');
    u32(static_cast<uint32_t>(s.size()));
    out_ += s;
  }
  void integer(int64_t v) {
    if (v >= 0 && v < 256) {
      op('K');
      out_ += static_cast<char>(v);
    } else if (v >= 0 && v < 65536) {
      op('M');
      out_ += static_cast<char>(v & 0xff);
      out_ += static_cast<char>(v >> 8);
    } else if (v >= INT32_MIN && v <= INT32_MAX) {
      op('J');
      u32(static_cast<uint32_t>(static_cast<int32_t>(v)));
    } else {
      op('\x8a');
      out_ += '\x08';
      for (int k = 0; k < 8; ++k)
        out_ += static_cast<char>((static_cast<uint64_t>(v) >> (8 * k)) & 0xff);
    }
  }
  void real(double v) {  // BINFLOAT, big-endian
    op('G');
    uint64_t u;
    std::memcpy(&u, &v, 8);
    for (int k = 7; k >= 0; --k) out_ += static_cast<char>((u >> (8 * k)) & 0xff);
  }
  void boolean(bool b) { op(b ? '\x88' : '\x89'); }
  void int_tuple(const std::vector<int64_t>& v) {
    if (v.empty()) return op(')');
    mark();
    for (auto x : v) integer(x);
    op('t');
  }
  void ordered_dict_new() {
    global("collections", "OrderedDict");
    op(')');
    op('R');
  }
  void u32(uint32_t v) {
    for (int k = 0; k < 4; ++k) out_ += static_cast<char>((v >> (8 * k)) & 0xff);
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

struct PlannedTensor {
  const TensorData* t;
  std::string key;
  int64_t offset, storage_numel;
};

void write_tensor(PickleWriter& w, const PlannedTensor& p) {
  w.global("torch._utils", "_rebuild_tensor_v2");
  w.mark();
  w.mark();
  w.str("storage");
  w.global("torch", storage_name(p.t->dtype));
  w.str(p.key);
  w.str("cpu");
  w.integer(p.storage_numel);
  w.op('t');
  w.op('Q');
  w.integer(p.offset);
  w.int_tuple(p.t->shape);
  std::vector<int64_t> stride(p.t->shape.size(), 1);
  for (size_t d = stride.size(); d-- > 1;) stride[d - 1] = stride[d] * p.t->shape[d];
  w.int_tuple(stride);
  w.boolean(false);
  w.ordered_dict_new();  // backward_hooks
  w.op('t');
  w.op('R');
}

// A zip of stored (uncompressed) entries, data aligned to 64 bytes like torch's writer.
class ZipWriter {
 public:
  void add(const std::string& name, const std::string& data) {
    const uint32_t crc = static_cast<uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size())));
    const size_t header_start = out_.size();
    const size_t base = header_start + 30 + name.size() + 4;  // + the padding field's header
    const uint16_t pad = static_cast<uint16_t>((64 - base % 64) % 64);
    u32(0x04034b50);
    u16(20), u16(0), u16(0), u16(0), u16(0x21);  // version, flags, stored, time, date 1980-01-01
    u32(crc), u32(static_cast<uint32_t>(data.size())), u32(static_cast<uint32_t>(data.size()));
    u16(static_cast<uint16_t>(name.size())), u16(static_cast<uint16_t>(4 + pad));
    out_ += name;
    u16(0x4246), u16(pad);  // "FB" padding extra field, as PyTorch writes
    out_.append(pad, 'Z');
    out_ += data;
    entries_.push_back(
        {name, crc, static_cast<uint32_t>(data.size()), static_cast<uint32_t>(header_start)});
  }
  std::string finish() {
    const size_t cd_start = out_.size();
    for (const auto& e : entries_) {
      u32(0x02014b50);
      u16(20), u16(20), u16(0), u16(0), u16(0), u16(0x21);
      u32(e.crc), u32(e.size), u32(e.size);
      u16(static_cast<uint16_t>(e.name.size())), u16(0), u16(0), u16(0), u16(0);
      u32(0), u32(e.offset);
      out_ += e.name;
    }
    const size_t cd_size = out_.size() - cd_start;
    u32(0x06054b50);
    u16(0), u16(0), u16(static_cast<uint16_t>(entries_.size())),
        u16(static_cast<uint16_t>(entries_.size()));
    u32(static_cast<uint32_t>(cd_size)), u32(static_cast<uint32_t>(cd_start)), u16(0);
    if (out_.size() > 0xffffffffu) throw_unsupported_size();
    return std::move(out_);
  }

 private:
  [[noreturn]] static void throw_unsupported_size() {
    throw Error(ErrorCode::kUnsupported, "torch checkpoint writer: files over 4 GiB (zip64)");
  }
  struct Entry {
    std::string name;
    uint32_t crc, size, offset;
  };
  void u16(uint16_t v) {
    out_ += static_cast<char>(v & 0xff);
    out_ += static_cast<char>(v >> 8);
  }
  void u32(uint32_t v) {
    for (int k = 0; k < 4; ++k) out_ += static_cast<char>((v >> (8 * k)) & 0xff);
  }
  std::string out_;
  std::vector<Entry> entries_;
};

}  // namespace

std::string serialize_torch_file(const SafeTensors& tensors, const TorchWriteOptions& options) {
  const auto& names = tensors.names();
  if (options.layout == TorchLayout::kTensor && names.size() != 1)
    throw_invalid("torch writer: the single-tensor layout needs exactly one tensor");
  // Storage plan: one per tensor, or one per dtype holding all tensors of that dtype.
  std::vector<PlannedTensor> plan;
  std::map<std::string, std::string> storages;  // key -> bytes
  std::map<DType, std::string> shared_key;
  for (const auto& n : names) {
    const TensorData& t = tensors.get(n);
    PlannedTensor p{&t, "", 0, t.numel()};
    if (options.shared_storage) {
      auto it = shared_key.find(t.dtype);
      if (it == shared_key.end())
        it = shared_key.emplace(t.dtype, std::to_string(shared_key.size())).first;
      p.key = it->second;
      p.offset = static_cast<int64_t>(storages[p.key].size() / dtype_size(t.dtype));
    } else {
      p.key = std::to_string(storages.size());
    }
    storages[p.key] += t.bytes;
    plan.push_back(p);
  }
  for (auto& p : plan)
    p.storage_numel = static_cast<int64_t>(storages[p.key].size() / dtype_size(p.t->dtype));

  PickleWriter w;
  w.proto();
  auto write_dict_items = [&](bool ordered) {
    if (ordered)
      w.ordered_dict_new();
    else
      w.op('}');
    w.mark();
    for (size_t i = 0; i < plan.size(); ++i) {
      w.str(names[i]);
      write_tensor(w, plan[i]);
    }
    w.op('u');
  };
  switch (options.layout) {
    case TorchLayout::kTensor:
      write_tensor(w, plan[0]);
      break;
    case TorchLayout::kStateDict:
      write_dict_items(false);
      break;
    case TorchLayout::kLightning: {
      w.op('}');
      w.mark();
      w.str("epoch"), w.integer(9999);
      w.str("global_step"), w.integer(1234567);  // BININT
      w.str("pytorch-lightning_version"), w.str("2.0.9");
      w.str("state_dict");
      write_dict_items(true);
      // OrderedDict state: {'_metadata': OrderedDict()} via BUILD, as state_dict() pickles.
      w.op('}'), w.str("_metadata"), w.ordered_dict_new(), w.op('s'), w.op('b');
      w.str("loops"), w.op('}');
      w.str("callbacks"), w.op('}');
      w.str("optimizer_states"), w.op(']'), w.op('}'), w.mark();
      w.str("state"), w.op('}');
      w.str("param_groups"), w.op(']'), w.op('}'), w.mark();
      w.str("lr"), w.real(1e-4);
      w.str("betas"), w.real(0.9), w.real(0.999), w.op('\x86');
      w.str("weight_decay"), w.real(0.01);
      w.str("amsgrad"), w.boolean(false);
      w.str("foreach"), w.op('N');
      w.str("params"), w.op(']'), w.mark(), w.integer(0), w.integer(70000), w.integer(1LL << 40),
          w.integer(-3), w.op('e');
      w.op('u'), w.op('a');  // param group dict into the list
      w.op('u'), w.op('a');  // optimizer state dict into optimizer_states
      w.str("lr_schedulers"), w.op(']');
      w.op('u');
      break;
    }
  }
  w.op('.');

  ZipWriter zip;
  const std::string root = options.root + "/";
  zip.add(root + "data.pkl", w.bytes());
  zip.add(root + "byteorder", "little");
  for (const auto& [key, bytes] : storages) zip.add(root + "data/" + key, bytes);
  zip.add(root + "version", "3\n");
  return zip.finish();
}

void write_torch_file(const std::string& path, const SafeTensors& tensors,
                      const TorchWriteOptions& options) {
  core::write_file_atomic(path, serialize_torch_file(tensors, options));
}

}  // namespace stmc::io
