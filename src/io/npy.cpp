#include "io/npy.h"

#include <algorithm>
#include <cstring>

#include "core/file_util.h"
#include "stmc/error.h"

namespace stmc::io {

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicLen = 6;

struct DescrInfo {
  DType dtype;
  const char* code;  // numpy type character + size, without byte order
};

constexpr DescrInfo kDescrs[] = {
    {DType::kF64, "f8"}, {DType::kF32, "f4"}, {DType::kF16, "f2"},
    {DType::kI64, "i8"}, {DType::kI32, "i4"}, {DType::kI16, "i2"},
    {DType::kI8, "i1"},  {DType::kU8, "u1"},  {DType::kBool, "b1"},
};

std::string numeric_descr(DType d, const std::string& label) {
  for (const auto& x : kDescrs)
    if (x.dtype == d) return (dtype_size(d) == 1 ? "|" : "<") + std::string(x.code);
  throw_invalid(label + ": dtype " + dtype_name(d) + " cannot be written to .npy");
}

std::string shape_literal(const std::vector<int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i)
    s += std::to_string(shape[i]) + (shape.size() == 1 ? "," : (i + 1 < shape.size() ? ", " : ""));
  return s + ")";
}

// UTF-8 -> code points (invalid sequences become U+FFFD).
std::vector<uint32_t> utf8_decode(const std::string& s) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    int n = 0;
    uint32_t cp = c;
    if (c >= 0x80) {
      if ((c >> 5) == 6) {
        n = 1, cp = c & 0x1F;
      } else if ((c >> 4) == 14) {
        n = 2, cp = c & 0x0F;
      } else if ((c >> 3) == 30) {
        n = 3, cp = c & 0x07;
      } else {
        n = -1;
      }
    }
    bool ok = n >= 0;
    for (int k = 1; ok && k <= n; ++k) {
      if (i + k >= s.size() || (static_cast<unsigned char>(s[i + k]) >> 6) != 2) {
        ok = false;
      } else {
        cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
      }
    }
    out.push_back(ok ? cp : 0xFFFD);
    i += ok ? n + 1 : 1;
  }
  return out;
}

void utf8_append(std::string& s, uint32_t cp) {
  if (cp < 0x80) {
    s += static_cast<char>(cp);
  } else if (cp < 0x800) {
    s += static_cast<char>(0xC0 | (cp >> 6));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    s += static_cast<char>(0xE0 | (cp >> 12));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    s += static_cast<char>(0xF0 | (cp >> 18));
    s += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// A minimal reader of the header dict literal.
struct Header {
  std::string descr;
  bool fortran = false;
  std::vector<int64_t> shape;
};

Header parse_header(const std::string& h, const std::string& label) {
  auto fail = [&](const std::string& what) -> void {
    throw_format(label + ": .npy header " + what + " (header: " + h.substr(0, 200) + ")");
  };
  Header out;
  auto value_of = [&](const char* key) -> size_t {
    const std::string k1 = std::string("'") + key + "'", k2 = std::string("\"") + key + "\"";
    size_t p = h.find(k1);
    if (p == std::string::npos) p = h.find(k2);
    if (p == std::string::npos) fail(std::string("has no '") + key + "'");
    p = h.find(':', p);
    if (p == std::string::npos) fail(std::string("has no value for '") + key + "'");
    ++p;
    while (p < h.size() && h[p] == ' ') ++p;
    return p;
  };
  size_t p = value_of("descr");
  if (p >= h.size() || (h[p] != '\'' && h[p] != '"'))
    fail("'descr' is not a string (structured dtypes are not supported)");
  const size_t e = h.find(h[p], p + 1);
  if (e == std::string::npos) fail("has an unterminated 'descr'");
  out.descr = h.substr(p + 1, e - p - 1);
  p = value_of("fortran_order");
  if (h.compare(p, 4, "True") == 0) {
    out.fortran = true;
  } else if (h.compare(p, 5, "False") != 0) {
    fail("'fortran_order' is neither True nor False");
  }
  p = value_of("shape");
  if (p >= h.size() || h[p] != '(') fail("'shape' is not a tuple");
  const size_t close = h.find(')', p);
  if (close == std::string::npos) fail("has an unterminated 'shape'");
  std::string inner = h.substr(p + 1, close - p - 1);
  size_t i = 0;
  while (i < inner.size()) {
    while (i < inner.size() && (inner[i] == ' ' || inner[i] == ',')) ++i;
    if (i >= inner.size()) break;
    size_t j = i;
    while (j < inner.size() && inner[j] >= '0' && inner[j] <= '9') ++j;
    if (j == i || j - i > 15) fail("has a bad 'shape' entry");
    out.shape.push_back(std::stoll(inner.substr(i, j - i)));
    i = j;
    while (i < inner.size() && inner[i] == ' ') ++i;
    if (i < inner.size() && inner[i] == 'L') ++i;  // Python 2 longs
  }
  return out;
}

}  // namespace

NpyArray NpyArray::numeric(TensorData t) {
  NpyArray a;
  a.tensor = std::move(t);
  return a;
}

NpyArray NpyArray::scalar_f64(double v) {
  return numeric(TensorData::from_f64({}, {v}));
}

NpyArray NpyArray::string(const std::string& s) {
  NpyArray a;
  a.is_text = true;
  a.tensor.shape = {};
  a.text = {s};
  return a;
}

std::string npy_serialize(const NpyArray& a) {
  std::string descr, data;
  if (a.is_text) {
    if (static_cast<int64_t>(a.text.size()) != a.tensor.numel())
      throw_internal("npy: text array size does not match its shape");
    size_t width = 1;
    std::vector<std::vector<uint32_t>> cps;
    for (const auto& s : a.text) {
      cps.push_back(utf8_decode(s));
      width = std::max(width, cps.back().size());
    }
    descr = "<U" + std::to_string(width);
    data.assign(width * 4 * cps.size(), '\0');
    for (size_t i = 0; i < cps.size(); ++i)
      for (size_t k = 0; k < cps[i].size(); ++k)
        for (int b = 0; b < 4; ++b)
          data[(i * width + k) * 4 + b] = static_cast<char>((cps[i][k] >> (8 * b)) & 0xFF);
  } else {
    descr = numeric_descr(a.tensor.dtype, "npy");
    if (static_cast<int64_t>(a.tensor.bytes.size()) !=
        a.tensor.numel() * static_cast<int64_t>(dtype_size(a.tensor.dtype)))
      throw_internal("npy: array bytes do not match its shape");
    data = a.tensor.bytes;
  }
  std::string header = "{'descr': '" + descr +
                       "', 'fortran_order': False, 'shape': " + shape_literal(a.tensor.shape) +
                       ", }";
  const bool v2 = header.size() + kMagicLen + 2 + 2 + 1 > 65535;
  const size_t prefix = kMagicLen + 2 + (v2 ? 4 : 2);
  const size_t total = (prefix + header.size() + 1 + 63) / 64 * 64;
  header.append(total - prefix - header.size() - 1, ' ');
  header += '\n';
  std::string out(kMagic, kMagicLen);
  out += static_cast<char>(v2 ? 2 : 1);
  out += '\0';
  const size_t hl = header.size();
  for (int b = 0; b < (v2 ? 4 : 2); ++b) out += static_cast<char>((hl >> (8 * b)) & 0xFF);
  out += header;
  out += data;
  return out;
}

NpyArray npy_parse(const std::string& bytes, const std::string& label) {
  if (bytes.size() < 10 || bytes.compare(0, kMagicLen, kMagic, kMagicLen) != 0)
    throw_format(label + ": not a .npy array (bad magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  if (major < 1 || major > 3)
    throw_format(label + ": unsupported .npy version " + std::to_string(major));
  const size_t len_bytes = major == 1 ? 2 : 4;
  size_t hl = 0;
  for (size_t b = 0; b < len_bytes; ++b)
    hl |= static_cast<size_t>(static_cast<unsigned char>(bytes[8 + b])) << (8 * b);
  const size_t start = 8 + len_bytes;
  if (start + hl > bytes.size())
    throw_format(label + ": .npy header runs past the end of the data");
  const Header h = parse_header(bytes.substr(start, hl), label);
  if (h.fortran)
    throw Error(ErrorCode::kUnsupported,
                label + ": Fortran-order arrays are not supported (save np.ascontiguousarray(a))");
  const std::string data = bytes.substr(start + hl);
  NpyArray a;
  a.tensor.shape = h.shape;
  int64_t numel = 1;
  for (auto s : h.shape) {
    if (s > (int64_t(1) << 40) / std::max<int64_t>(numel, 1))
      throw_format(label + ": .npy shape is too large");
    numel *= s;
  }
  if (h.descr.size() < 3) throw_format(label + ": bad .npy descr '" + h.descr + "'");
  const char order = h.descr[0];
  const std::string code = h.descr.substr(1);
  if (code[0] == 'U' || code[0] == 'S') {  // text
    size_t width = 0;
    for (size_t k = 1; k < code.size(); ++k) {
      if (code[k] < '0' || code[k] > '9' || width > 100000)
        throw_format(label + ": bad .npy descr '" + h.descr + "'");
      width = width * 10 + static_cast<size_t>(code[k] - '0');
    }
    const size_t unit = code[0] == 'U' ? 4 : 1;
    // Each element is one string: a bound on their number, whatever their width (a '<U0'
    // array of 2^40 empty strings is 247 bytes on disk).
    if (numel > static_cast<int64_t>(kMaxNpyTextElements))
      throw_format(label + ": .npy text array of " + std::to_string(numel) + " strings; at most " +
                   std::to_string(kMaxNpyTextElements) + " are read");
    if (data.size() < width * unit * static_cast<size_t>(numel))
      throw_format(label + ": .npy data is shorter than its shape");
    a.is_text = true;
    for (int64_t i = 0; i < numel; ++i) {
      std::string s;
      for (size_t k = 0; k < width; ++k) {
        uint32_t cp = 0;
        for (size_t b = 0; b < unit; ++b) {
          const size_t bi = order == '>' ? unit - 1 - b : b;
          cp |= static_cast<uint32_t>(static_cast<unsigned char>(data[(i * width + k) * unit + bi]))
                << (8 * b);
        }
        if (cp == 0) break;  // numpy pads with NULs
        if (unit == 1) {
          s += static_cast<char>(cp);
        } else {
          utf8_append(s, cp);
        }
      }
      a.text.push_back(s);
    }
    return a;
  }
  const DescrInfo* info = nullptr;
  for (const auto& x : kDescrs)
    if (code == x.code) info = &x;
  if (info == nullptr || (order != '<' && order != '>' && order != '|' && order != '='))
    throw Error(ErrorCode::kUnsupported, label + ": .npy dtype '" + h.descr +
                                             "' is not supported (use f8, f4, i8, i4, u1 or b1)");
  const size_t sz = dtype_size(info->dtype);
  if (data.size() < sz * numel)
    throw_format(label + ": .npy data holds " + std::to_string(data.size()) +
                 " bytes, its shape needs " + std::to_string(sz * numel));
  a.tensor.dtype = info->dtype;
  a.tensor.bytes = data.substr(0, sz * numel);
  if (order == '>' && sz > 1)
    for (int64_t i = 0; i < numel; ++i)
      std::reverse(a.tensor.bytes.begin() + i * sz, a.tensor.bytes.begin() + (i + 1) * sz);
  return a;
}

}  // namespace stmc::io
