// Python-compatible text helpers used by the timeline reader and writer, so that files read and
// written here behave exactly as in the reference's Python (spec §1): `str.strip()`,
// `float(str)`, `str(float)` (repr), and strict UTF-8 decoding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace stmc::core {

// `s.strip()`: removes leading/trailing whitespace as Python's str.isspace() defines it
// (ASCII \t\n\v\f\r, space, \x1c-\x1f and the Unicode White_Space code points, UTF-8 encoded).
std::string_view py_strip(std::string_view s);

enum class FloatParse { kOk, kNotANumber, kNotFinite };
// `float(s)` for an already stripped string: optional sign, decimal digits with optional '_'
// between digits, fraction, exponent; "inf"/"nan" are recognised but reported as kNotFinite.
// Correctly rounded (std::from_chars), like CPython.
FloatParse py_parse_float(std::string_view s, double* out);

// `str(x)` / `repr(x)` of a Python float: the shortest digits that round-trip, fixed notation
// for 1e-4 <= |x| < 1e16 (always with a ".0" when integral), else "d.ddde+XX".
std::string py_float_repr(double x);

// Where the first invalid UTF-8 sequence starts (Python's strict "utf-8" codec: no overlongs,
// no surrogates, nothing above U+10FFFF), or nullopt if `s` is valid.
std::optional<size_t> find_invalid_utf8(std::string_view s);

}  // namespace stmc::core
