// Native readers and a writer for PyTorch checkpoints (no Python): the zip format of torch.save
// since PyTorch 1.6 (`<root>/data.pkl` pickle + `<root>/data/<key>` raw little-endian storages +
// `<root>/version`), as used by `torch.save(state_dict)` and Lightning `.ckpt` files.
//
// Tensors in the pickle are `torch._utils._rebuild_tensor_v2(storage, storage_offset, size,
// stride, requires_grad, backward_hooks)` with storage a persistent id
// `('storage', torch.FloatStorage, key, location, numel)`; storage offsets and strides are
// honoured (views are materialised contiguous). The legacy pre-1.6 format is rejected.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/pickle.h"
#include "io/safetensors.h"

namespace stmc::io {

// Bounds of the reader (docs/reliability.md): one inflated zip entry (a storage), the file
// itself (core::kMaxInputFileBytes), the pickle (kMaxPickleBytes, io/pickle.h).
inline constexpr uint64_t kMaxTorchEntryBytes = uint64_t(2) << 30;  // 2 GiB

// The unpickled top-level object. Tensors appear as kObject values whose callable is
// torch._utils._rebuild_tensor_v2 / _rebuild_parameter; use torch_value_to_tensor on them.
struct TorchFile {
  std::string label;
  PickleRef root;
  // Storages by index (kOpaque.i of the persistent-load result): dtype + raw bytes.
  std::vector<TensorData> storages;
};

TorchFile read_torch_file(const std::string& path);
TorchFile parse_torch_file(const std::string& bytes, const std::string& label);
// Another pickle of the same kind of zip: `<root>/<pickle_name>` with its storages under
// `<root>/<storage_dir>/<key>`, where <root> is the folder holding data.pkl. E.g. a TorchScript
// archive's "constants.pkl" (storages in "constants"). Never executes code.
TorchFile parse_torch_pickle(const std::string& zip_bytes, const std::string& label,
                             const std::string& pickle_name, const std::string& storage_dir);

// Entry names of a zip archive held in memory, and one entry's bytes (nullopt when absent).
std::vector<std::string> zip_entry_names(const std::string& zip_bytes, const std::string& label);
std::optional<std::string> zip_read_entry(const std::string& zip_bytes, const std::string& name,
                                          const std::string& label);

// True when `v` is a tensor (a rebuilt tensor or parameter).
bool torch_value_is_tensor(const PickleValue& v);
// Materialises a tensor value contiguously; `what` names it in errors.
TensorData torch_value_to_tensor(const TorchFile& f, const PickleValue& v, const std::string& what);

// The state dict of a checkpoint, tensors in file order: the top-level dict when its values are
// tensors (torch.save(model.state_dict())), else its "state_dict" entry (Lightning .ckpt).
// Non-tensor entries of the state dict are skipped. Errors name the file.
SafeTensors read_torch_state_dict(const std::string& path);
SafeTensors torch_state_dict(const TorchFile& f);
// A file holding one tensor (torch.save(tensor), e.g. the reference's motion_stats/mean.pt).
TensorData read_torch_tensor(const std::string& path);

// Writing, for interoperability and test fixtures. Layouts:
//  kStateDict: a dict {name: tensor} (what torch.save(model.state_dict()) gives);
//  kLightning: {"epoch", "global_step", "pytorch-lightning_version", "state_dict": OrderedDict,
//               "optimizer_states", "lr_schedulers", "callbacks"} like a Lightning 2.0 .ckpt;
//  kTensor: the single tensor of `tensors` (exactly one).
enum class TorchLayout { kStateDict, kLightning, kTensor };
struct TorchWriteOptions {
  TorchLayout layout = TorchLayout::kStateDict;
  // All tensors of one dtype in one storage at increasing offsets (as views of a shared buffer
  // are saved); exercises storage offsets on reading.
  bool shared_storage = false;
  std::string root = "archive";  // the zip's top folder
};
std::string serialize_torch_file(const SafeTensors& tensors, const TorchWriteOptions& options);
void write_torch_file(const std::string& path, const SafeTensors& tensors,
                      const TorchWriteOptions& options);

}  // namespace stmc::io
