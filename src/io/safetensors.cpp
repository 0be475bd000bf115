#include "io/safetensors.h"

#include <cstring>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include "core/file_util.h"
#include "core/json_input.h"
#include "stmc/error.h"

namespace stmc::io {

namespace {
struct DTypeInfo {
  DType d;
  const char* name;
  size_t size;
};
constexpr DTypeInfo kDTypes[] = {{DType::kF64, "F64", 8}, {DType::kF32, "F32", 4},
                                 {DType::kF16, "F16", 2}, {DType::kBF16, "BF16", 2},
                                 {DType::kI64, "I64", 8}, {DType::kI32, "I32", 4},
                                 {DType::kI16, "I16", 2}, {DType::kI8, "I8", 1},
                                 {DType::kU8, "U8", 1},   {DType::kBool, "BOOL", 1}};

float half_to_float(uint16_t h) {
  const uint32_t sign = (h >> 15) & 1, exp = (h >> 10) & 0x1f, mant = h & 0x3ff;
  float v;
  if (exp == 0) {
    v = std::ldexp(static_cast<float>(mant), -24);
  } else if (exp == 31) {
    v = mant ? NAN : INFINITY;
  } else {
    v = std::ldexp(static_cast<float>(mant | 0x400), static_cast<int>(exp) - 25);
  }
  return sign ? -v : v;
}

template <typename T>
T load_le(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // the build targets little-endian hosts only
  return v;
}

template <typename Out>
std::vector<Out> convert(const TensorData& t) {
  const int64_t n = t.numel();
  std::vector<Out> out(static_cast<size_t>(n));
  const char* p = t.bytes.data();
  for (int64_t i = 0; i < n; ++i) {
    double v = 0;
    switch (t.dtype) {
      case DType::kF64:
        v = load_le<double>(p + 8 * i);
        break;
      case DType::kF32:
        v = load_le<float>(p + 4 * i);
        break;
      case DType::kF16:
        v = half_to_float(load_le<uint16_t>(p + 2 * i));
        break;
      case DType::kBF16: {
        const uint32_t bits = static_cast<uint32_t>(load_le<uint16_t>(p + 2 * i)) << 16;
        float f;
        std::memcpy(&f, &bits, 4);
        v = f;
        break;
      }
      case DType::kI64: {
        if constexpr (std::is_integral_v<Out>) {
          out[i] = static_cast<Out>(load_le<int64_t>(p + 8 * i));
          continue;
        }
        v = static_cast<double>(load_le<int64_t>(p + 8 * i));
        break;
      }
      case DType::kI32:
        v = load_le<int32_t>(p + 4 * i);
        break;
      case DType::kI16:
        v = load_le<int16_t>(p + 2 * i);
        break;
      case DType::kI8:
        v = load_le<int8_t>(p + i);
        break;
      case DType::kU8:
      case DType::kBool:
        v = static_cast<uint8_t>(p[i]);
        break;
    }
    out[i] = static_cast<Out>(v);
  }
  return out;
}

template <typename T>
TensorData make(DType d, std::vector<int64_t> shape, const std::vector<T>& v) {
  TensorData t;
  t.dtype = d;
  t.shape = std::move(shape);
  if (t.numel() != static_cast<int64_t>(v.size()))
    throw_internal("safetensors: tensor data size does not match its shape");
  t.bytes.assign(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  return t;
}
}  // namespace

const char* dtype_name(DType d) {
  for (const auto& i : kDTypes)
    if (i.d == d) return i.name;
  return "?";
}
size_t dtype_size(DType d) {
  for (const auto& i : kDTypes)
    if (i.d == d) return i.size;
  return 0;
}
DType dtype_from_name(const std::string& name) {
  for (const auto& i : kDTypes)
    if (name == i.name) return i.d;
  throw_format("safetensors: unsupported dtype \"" + name + "\"");
}

int64_t TensorData::numel() const {
  int64_t n = 1;
  for (auto s : shape) n *= s;
  return n;
}
std::vector<double> TensorData::to_f64() const {
  return convert<double>(*this);
}
std::vector<float> TensorData::to_f32() const {
  return convert<float>(*this);
}
std::vector<int64_t> TensorData::to_i64() const {
  return convert<int64_t>(*this);
}
TensorData TensorData::from_f64(std::vector<int64_t> s, const std::vector<double>& v) {
  return make(DType::kF64, std::move(s), v);
}
TensorData TensorData::from_f32(std::vector<int64_t> s, const std::vector<float>& v) {
  return make(DType::kF32, std::move(s), v);
}
TensorData TensorData::from_i64(std::vector<int64_t> s, const std::vector<int64_t>& v) {
  return make(DType::kI64, std::move(s), v);
}
TensorData TensorData::from_u8(std::vector<int64_t> s, const std::vector<uint8_t>& v) {
  return make(DType::kU8, std::move(s), v);
}

SafeTensors SafeTensors::load(const std::string& path) {
  return parse(core::read_file(path), path);
}

SafeTensors SafeTensors::parse(const std::string& bytes, const std::string& label) {
  SafeTensors st;
  st.label_ = label;
  if (bytes.size() < 8) throw_format(label + ": not a safetensors file (shorter than 8 bytes)");
  const uint64_t n = load_le<uint64_t>(bytes.data());
  if (n > bytes.size() - 8)
    throw_format(label + ": safetensors header length " + std::to_string(n) +
                 " exceeds the file size");
  nlohmann::json header;
  if (const auto bad = core::parse_json_input(std::string_view(bytes).substr(8, n), header)) {
    throw_format(label + ": safetensors header is not valid JSON: " + core::describe(*bad));
  }
  if (!header.is_object()) throw_format(label + ": safetensors header is not a JSON object");
  const uint64_t data_start = 8 + n;
  const uint64_t data_size = bytes.size() - data_start;
  if (header.size() > kMaxSafetensorsEntries)
    throw_format(label + ": safetensors header lists " + std::to_string(header.size()) +
                 " entries, more than the " + std::to_string(kMaxSafetensorsEntries) + " allowed");
  struct Range {
    uint64_t begin, end;
    std::string name;
  };
  std::vector<Range> ranges;
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    if (name == "__metadata__") {
      if (!it->is_object()) throw_format(label + ": __metadata__ is not an object");
      for (auto m = it->begin(); m != it->end(); ++m) {
        if (!m->is_string())
          throw_format(label + ": metadata \"" + core::excerpt(m.key(), 60) + "\" is not a string");
        st.metadata_[m.key()] = m->get<std::string>();
      }
      continue;
    }
    const auto& e = *it;
    const std::string where = label + ": tensor \"" + core::excerpt(name, 100) + "\"";
    if (!e.is_object() || !e.contains("dtype") || !e.contains("shape") ||
        !e.contains("data_offsets"))
      throw_format(where + ": entry needs dtype, shape and data_offsets");
    TensorData t;
    if (!e["dtype"].is_string()) throw_format(where + ": dtype must be a string");
    try {
      t.dtype = dtype_from_name(e["dtype"].get<std::string>());
    } catch (const Error& err) {
      throw_format(where + ": " + err.what());
    }
    const auto& shape = e["shape"];
    if (!shape.is_array() || shape.size() > kMaxTensorRank)
      throw_format(where + ": shape must be an array of at most " + std::to_string(kMaxTensorRank) +
                   " sizes");
    uint64_t numel = 1;
    bool overflow = false;
    for (const auto& s : shape) {
      if (!s.is_number_integer() || s.get<int64_t>() < 0)
        throw_format(where + ": shape entries must be non-negative integers");
      const uint64_t d = static_cast<uint64_t>(s.get<int64_t>());
      overflow |= __builtin_mul_overflow(numel, d, &numel);
      t.shape.push_back(s.get<int64_t>());
    }
    for (const int64_t d : t.shape) overflow &= d != 0;
    if (overflow) throw_format(where + ": shape is larger than the file's data");
    const auto& off = e["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() ||
        !off[1].is_number_unsigned())
      throw_format(where + ": data_offsets must be [begin, end], non-negative integers");
    const uint64_t b = off[0].get<uint64_t>(), en = off[1].get<uint64_t>();
    if (b > en || en > data_size) throw_format(where + ": data_offsets out of the file's data");
    if (numel > data_size || en - b != numel * dtype_size(t.dtype))
      throw_format(where + ": data size " + std::to_string(en - b) +
                   " does not match shape and dtype");
    t.bytes.assign(bytes.data() + data_start + b, en - b);
    ranges.push_back(Range{b, en, name});
    st.tensors_.emplace(name, std::move(t));
  }
  std::sort(ranges.begin(), ranges.end(), [](const Range& a, const Range& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  for (size_t i = 0; i < ranges.size(); ++i) {
    if (i > 0 && ranges[i].begin < ranges[i].end && ranges[i].begin < ranges[i - 1].end)
      throw_format(label + ": tensors \"" + core::excerpt(ranges[i - 1].name, 100) + "\" and \"" +
                   core::excerpt(ranges[i].name, 100) + "\" overlap in the data (bytes " +
                   std::to_string(ranges[i].begin) + " to " +
                   std::to_string(std::min(ranges[i].end, ranges[i - 1].end)) + ")");
    st.order_.push_back(ranges[i].name);
  }
  return st;
}

const TensorData& SafeTensors::get(const std::string& name) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end()) throw_format(label_ + ": tensor \"" + name + "\" is missing");
  return it->second;
}

void SafeTensors::add(const std::string& name, TensorData t) {
  if (name == "__metadata__") throw_internal("safetensors: reserved tensor name");
  if (tensors_.count(name) == 0) order_.push_back(name);
  tensors_[name] = std::move(t);
}

std::string SafeTensors::serialize() const {
  // nlohmann::ordered_json keeps insertion order, so the header lists tensors in data order.
  nlohmann::ordered_json header;
  if (!metadata_.empty()) {
    nlohmann::ordered_json meta = nlohmann::ordered_json::object();
    for (const auto& [k, v] : metadata_) meta[k] = v;
    header["__metadata__"] = meta;
  }
  uint64_t offset = 0;
  for (const auto& name : order_) {
    const auto& t = tensors_.at(name);
    header[name] = {{"dtype", dtype_name(t.dtype)},
                    {"shape", t.shape},
                    {"data_offsets", {offset, offset + t.bytes.size()}}};
    offset += t.bytes.size();
  }
  std::string h = header.dump();
  while ((8 + h.size()) % 8 != 0) h.push_back(' ');
  std::string out(8, '\0');
  const uint64_t n = h.size();
  std::memcpy(out.data(), &n, 8);
  out += h;
  out.reserve(out.size() + offset);
  for (const auto& name : order_) out += tensors_.at(name).bytes;
  return out;
}

void SafeTensors::save(const std::string& path) const {
  core::write_file_atomic(path, serialize());
}

}  // namespace stmc::io
