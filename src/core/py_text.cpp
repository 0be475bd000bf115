#include "core/py_text.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace stmc::core {

namespace {

bool is_ascii_space(unsigned char c) {
  return c == ' ' || (c >= 0x09 && c <= 0x0d) || (c >= 0x1c && c <= 0x1f);
}

bool is_unicode_space(uint32_t cp) {
  return cp == 0x85 || cp == 0xa0 || cp == 0x1680 || (cp >= 0x2000 && cp <= 0x200a) ||
         cp == 0x2028 || cp == 0x2029 || cp == 0x202f || cp == 0x205f || cp == 0x3000;
}

// Decodes the (valid) UTF-8 code point starting at s[i]; returns its length, 0 if invalid.
size_t decode_utf8(std::string_view s, size_t i, uint32_t* cp) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c0 = b(i);
  if (c0 < 0x80) {
    *cp = c0;
    return 1;
  }
  size_t n = 0;
  uint32_t v = 0;
  uint32_t min = 0;
  if (c0 >= 0xc2 && c0 <= 0xdf) {
    n = 2, v = c0 & 0x1f, min = 0x80;
  } else if (c0 >= 0xe0 && c0 <= 0xef) {
    n = 3, v = c0 & 0x0f, min = 0x800;
  } else if (c0 >= 0xf0 && c0 <= 0xf4) {
    n = 4, v = c0 & 0x07, min = 0x10000;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((b(i + k) & 0xc0) != 0x80) return 0;
    v = (v << 6) | (b(i + k) & 0x3f);
  }
  if (v < min || v > 0x10ffff || (v >= 0xd800 && v <= 0xdfff)) return 0;
  *cp = v;
  return n;
}

// Length of the whitespace code point ending at s[end-1], 0 if none.
size_t trailing_space_len(std::string_view s, size_t end) {
  if (end == 0) return 0;
  if (is_ascii_space(static_cast<unsigned char>(s[end - 1]))) return 1;
  for (size_t n = 2; n <= 3 && n <= end; ++n) {
    uint32_t cp = 0;
    if (decode_utf8(s, end - n, &cp) == n && is_unicode_space(cp)) return n;
  }
  return 0;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (x != b[i]) return false;
  }
  return true;
}

}  // namespace

std::string_view py_strip(std::string_view s) {
  size_t begin = 0;
  while (begin < s.size()) {
    if (is_ascii_space(static_cast<unsigned char>(s[begin]))) {
      ++begin;
      continue;
    }
    uint32_t cp = 0;
    const size_t n = decode_utf8(s, begin, &cp);
    if (n > 1 && is_unicode_space(cp)) {
      begin += n;
      continue;
    }
    break;
  }
  size_t end = s.size();
  while (end > begin) {
    const size_t n = trailing_space_len(s, end);
    if (n == 0) break;
    end -= n;
  }
  return s.substr(begin, end - begin);
}

FloatParse py_parse_float(std::string_view s, double* out) {
  std::string_view body = s;
  bool negative = false;
  if (!body.empty() && (body[0] == '+' || body[0] == '-')) {
    negative = body[0] == '-';
    body.remove_prefix(1);
  }
  if (iequals(body, "inf") || iequals(body, "infinity") || iequals(body, "nan")) {
    return FloatParse::kNotFinite;
  }
  // Underscores are allowed only between two digits (PEP 515).
  std::string clean;
  clean.reserve(body.size());
  for (size_t i = 0; i < body.size(); ++i) {
    const char c = body[i];
    if (c == '_') {
      const bool ok = i > 0 && i + 1 < body.size() &&
                      std::isdigit(static_cast<unsigned char>(body[i - 1])) &&
                      std::isdigit(static_cast<unsigned char>(body[i + 1]));
      if (!ok) return FloatParse::kNotANumber;
      continue;
    }
    const bool allowed = std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == 'e' ||
                         c == 'E' || c == '+' || c == '-';
    if (!allowed) return FloatParse::kNotANumber;
    clean.push_back(c);
  }
  if (clean.empty() || clean[0] == '+' || clean[0] == '-') return FloatParse::kNotANumber;
  double v = 0.0;
  const char* first = clean.data();
  const char* last = clean.data() + clean.size();
  const auto res = std::from_chars(first, last, v, std::chars_format::general);
  if (res.ec == std::errc::result_out_of_range) {
    // Python gives inf for overflow and 0.0 for underflow: both are handled by strtod.
    v = std::strtod(clean.c_str(), nullptr);
  } else if (res.ec != std::errc() || res.ptr != last) {
    return FloatParse::kNotANumber;
  }
  if (!std::isfinite(v)) return FloatParse::kNotFinite;
  *out = negative ? -v : v;
  return FloatParse::kOk;
}

std::string py_float_repr(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x < 0 ? "-inf" : "inf";
  if (x == 0.0) return std::signbit(x) ? "-0.0" : "0.0";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::scientific);
  std::string sci(buf, res.ptr);  // "-d.ddde+XX"
  std::string sign;
  if (sci[0] == '-') {
    sign = "-";
    sci.erase(0, 1);
  }
  const size_t e_pos = sci.find('e');
  std::string digits = sci.substr(0, e_pos);
  digits.erase(std::remove(digits.begin(), digits.end(), '.'), digits.end());
  const int exp10 = std::atoi(sci.c_str() + e_pos + 1);
  const int decpt = exp10 + 1;  // x = 0.DIGITS * 10^decpt
  const int nd = static_cast<int>(digits.size());
  std::string out;
  if (decpt > -4 && decpt <= 16) {
    if (decpt <= 0) {
      out = "0." + std::string(static_cast<size_t>(-decpt), '0') + digits;
    } else if (decpt >= nd) {
      out = digits + std::string(static_cast<size_t>(decpt - nd), '0') + ".0";
    } else {
      out = digits.substr(0, static_cast<size_t>(decpt)) + "." +
            digits.substr(static_cast<size_t>(decpt));
    }
  } else {
    out = digits.substr(0, 1);
    if (nd > 1) out += "." + digits.substr(1);
    char e[16];
    std::snprintf(e, sizeof(e), "e%c%02d", exp10 < 0 ? '-' : '+', exp10 < 0 ? -exp10 : exp10);
    out += e;
  }
  return sign + out;
}

std::optional<size_t> find_invalid_utf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    uint32_t cp = 0;
    const size_t n = decode_utf8(s, i, &cp);
    if (n == 0) return i;
    i += n;
  }
  return std::nullopt;
}

}  // namespace stmc::core
