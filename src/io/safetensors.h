// safetensors read/write (https://github.com/huggingface/safetensors format): 8-byte LE header
// length N, N bytes of JSON {name: {dtype, shape, data_offsets}} (+ "__metadata__": {str: str}),
// then raw little-endian data. Offsets are relative to the data start.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace stmc::io {

enum class DType { kF64, kF32, kF16, kBF16, kI64, kI32, kI16, kI8, kU8, kBool };

const char* dtype_name(DType d);  // "F64", ...
size_t dtype_size(DType d);
DType dtype_from_name(const std::string& name);  // throws Error(kFormat)

struct TensorData {
  DType dtype = DType::kF32;
  std::vector<int64_t> shape;
  std::string bytes;  // raw little-endian data, size = numel * dtype_size

  int64_t numel() const;
  // Converting accessors: any numeric dtype to double / float / int64 (F16/BF16 included).
  std::vector<double> to_f64() const;
  std::vector<float> to_f32() const;
  std::vector<int64_t> to_i64() const;

  static TensorData from_f64(std::vector<int64_t> shape, const std::vector<double>& v);
  static TensorData from_f32(std::vector<int64_t> shape, const std::vector<float>& v);
  static TensorData from_i64(std::vector<int64_t> shape, const std::vector<int64_t>& v);
  static TensorData from_u8(std::vector<int64_t> shape, const std::vector<uint8_t>& v);
};

// Bounds of a safetensors header (docs/reliability.md); the shipped model file has 70 entries.
inline constexpr size_t kMaxSafetensorsEntries = 100000;
inline constexpr size_t kMaxTensorRank = 8;

class SafeTensors {
 public:
  // Parses and validates a whole file (header JSON, dtypes, shapes vs. offsets, overlaps).
  // Errors name the file and the tensor.
  static SafeTensors load(const std::string& path);
  static SafeTensors parse(const std::string& bytes, const std::string& label = "<memory>");

  bool has(const std::string& name) const { return tensors_.count(name) != 0; }
  // Throws Error(kFormat) naming the file and tensor when absent.
  const TensorData& get(const std::string& name) const;
  // Tensor names in file (data-offset) order.
  const std::vector<std::string>& names() const { return order_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }

  void add(const std::string& name, TensorData t);
  void set_metadata(const std::string& key, const std::string& value) { metadata_[key] = value; }

  std::string serialize() const;
  // Atomic write (temp file + rename).
  void save(const std::string& path) const;

 private:
  std::string label_;
  std::map<std::string, TensorData> tensors_;
  std::vector<std::string> order_;
  std::map<std::string, std::string> metadata_;
};

}  // namespace stmc::io
