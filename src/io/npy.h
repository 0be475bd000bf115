// NumPy .npy arrays (https://numpy.org/doc/stable/reference/generated/numpy.lib.format.html):
// magic "\x93NUMPY", version, header length (u16 LE for 1.0, u32 LE for 2.0/3.0), a Python dict
// literal {'descr': '<f8', 'fortran_order': False, 'shape': (T, 3), } padded with spaces and a
// newline so the data starts on a 64-byte boundary, then the raw C-order data.
//
// Written: version 1.0 (2.0 if the header is too long), little-endian, C order; dtypes f8 f4 f2
// i8 i4 i2 i1 u1 b1, and unicode text '<U{n}' (UTF-32LE, e.g. AMASS "gender").
// Read: the same plus big-endian numeric data (byte-swapped) and byte strings '|S{n}'.
// Fortran-order arrays and other dtypes are rejected with Error(kUnsupported) naming the array.
#pragma once

#include <string>
#include <vector>

#include "io/safetensors.h"

namespace stmc::io {

// The most strings a text (<U / S) array may hold (docs/reliability.md); numeric arrays are
// bounded by their data.
inline constexpr size_t kMaxNpyTextElements = 1000000;

struct NpyArray {
  // Numeric arrays: dtype, shape ({} for a 0-d scalar) and little-endian bytes, with
  // TensorData's converting accessors.
  TensorData tensor;
  // Text arrays ('<U' / '|S'): tensor.shape holds the shape, `text` the numel strings.
  bool is_text = false;
  std::vector<std::string> text;

  static NpyArray numeric(TensorData t);
  static NpyArray scalar_f64(double v);
  static NpyArray string(const std::string& s);  // 0-d '<U{len}' (ASCII/UTF-8 input)
};

std::string npy_serialize(const NpyArray& a);
// `label` names the array in errors (file, or "archive.npz:name.npy").
NpyArray npy_parse(const std::string& bytes, const std::string& label);

}  // namespace stmc::io
