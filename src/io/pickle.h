// A small, safe Python pickle reader (protocols 0-5, the opcodes torch.save and Lightning use).
// It never executes code: GLOBAL/STACK_GLOBAL produce a named reference, and REDUCE/NEWOBJ/BUILD
// on it produce an inert Object value recording the callable, its arguments and state. The
// caller interprets the few callables it knows (torch._utils._rebuild_tensor_v2,
// collections.OrderedDict, ...). Persistent ids (BINPERSID) are resolved by a callback.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace stmc::io {

struct PickleValue;
using PickleRef = std::shared_ptr<PickleValue>;

struct PickleValue {
  enum class Kind {
    kNone,
    kBool,
    kInt,
    kFloat,
    kString,  // str (UTF-8)
    kBytes,
    kTuple,
    kList,
    kDict,  // also OrderedDict / defaultdict: items in insertion order
    kSet,
    kGlobal,  // a module attribute reference: module + name
    kObject,  // the result of calling / instantiating a Global: callable, args, state
    kOpaque,  // a value produced by the persistent-load callback (see `opaque_id`)
  };
  Kind kind = Kind::kNone;
  bool b = false;
  int64_t i = 0;  // kInt (values beyond int64 are rejected), kOpaque id
  double f = 0;
  std::string s;                                      // kString, kBytes; kGlobal: "module.name"
  std::vector<PickleRef> items;                       // tuple, list, set; kObject: args
  std::vector<std::pair<PickleRef, PickleRef>> dict;  // kDict
  PickleRef callable;  // kObject: the kGlobal called (or instantiated)
  PickleRef state;     // kObject: BUILD state, when any
  // 1 for a scalar, 1 + the deepest child for a container (bounded by kMaxPickleDepth).
  int depth = 1;
  // Set once the value is inside a container (or an object's state): it is not changed after
  // that, so the values form no cycle and each depth stays exact.
  bool contained = false;

  bool is_global(const char* qualified) const { return kind == Kind::kGlobal && s == qualified; }
  // Dict lookup by string key; nullptr when absent or not a dict.
  PickleRef find(const std::string& key) const;
  std::string kind_name() const;
};

// Bounds of the reader (docs/reliability.md): nesting (torch checkpoints nest under 10
// levels; every value is freed recursively, so this bounds the stack) and the pickle's size.
inline constexpr int kMaxPickleDepth = 1000;
inline constexpr size_t kMaxPickleBytes = size_t(256) << 20;  // 256 MiB

// Resolves a persistent id (the BINPERSID argument) to a value (e.g. a storage handle).
using PersistentLoad = std::function<PickleRef(const PickleRef& pid)>;

// Runs the pickle in `bytes` and returns the top-level value. Errors (Error kFormat) name
// `label`, the byte offset and the opcode: also nesting deeper than kMaxPickleDepth, a value
// put inside itself, and changing a value that is already inside another (which Python's
// pickler never writes).
PickleRef unpickle(const std::string& bytes, const PersistentLoad& persistent_load,
                   const std::string& label);

// Builds an int value (readers and writers).
PickleRef pickle_int(int64_t v);

}  // namespace stmc::io
