#include "io/pickle.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unordered_map>

#include "stmc/error.h"

namespace stmc::io {

namespace {

using Kind = PickleValue::Kind;

PickleRef make(Kind k) {
  auto v = std::make_shared<PickleValue>();
  v->kind = k;
  return v;
}

// The opcodes of pickle protocols 0-5 (CPython Lib/pickletools.py names).
enum Op : uint8_t {
  kMark = '(',
  kStop = '.',
  kPop = '0',
  kPopMark = '1',
  kDup = '2',
  kFloat = 'F',
  kInt = 'I',
  kBinInt = 'J',
  kBinInt1 = 'K',
  kLong = 'L',
  kBinInt2 = 'M',
  kNone = 'N',
  kPersId = 'P',
  kBinPersId = 'Q',
  kReduce = 'R',
  kString = 'S',
  kBinString = 'T',
  kShortBinString = 'U',
  kUnicode = 'V',
  kBinUnicode = 'X',
  kAppend = 'a',
  kBuild = 'b',
  kGlobal = 'c',
  kDict = 'd',
  kEmptyDict = '}',
  kAppends = 'e',
  kGet = 'g',
  kBinGet = 'h',
  kLongBinGet = 'j',
  kList = 'l',
  kEmptyList = ']',
  kPut = 'p',
  kBinPut = 'q',
  kLongBinPut = 'r',
  kSetItem = 's',
  kTuple = 't',
  kEmptyTuple = ')',
  kSetItems = 'u',
  kBinFloat = 'G',
  kProto = 0x80,
  kNewObj = 0x81,
  kTuple1 = 0x85,
  kTuple2 = 0x86,
  kTuple3 = 0x87,
  kNewTrue = 0x88,
  kNewFalse = 0x89,
  kLong1 = 0x8a,
  kLong4 = 0x8b,
  kBinBytes = 'B',
  kShortBinBytes = 'C',
  kShortBinUnicode = 0x8c,
  kBinUnicode8 = 0x8d,
  kBinBytes8 = 0x8e,
  kEmptySet = 0x8f,
  kAddItems = 0x90,
  kFrozenSet = 0x91,
  kNewObjEx = 0x92,
  kStackGlobal = 0x93,
  kMemoize = 0x94,
  kFrame = 0x95,
  kByteArray8 = 0x96,
  kReadOnlyBuffer = 0x98,
};

class Machine {
 public:
  Machine(const std::string& bytes, const PersistentLoad& pl, const std::string& label)
      : b_(bytes), pl_(pl), label_(label) {}

  PickleRef run() {
    while (true) {
      if (pos_ >= b_.size()) fail("the pickle ends without STOP");
      op_pos_ = pos_;
      op_ = static_cast<uint8_t>(b_[pos_++]);
      if (op_ == kStop) {
        if (stack_.empty()) fail("STOP with an empty stack");
        return stack_.back();
      }
      step();
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    char buf[96];
    std::snprintf(buf, sizeof buf, " (pickle byte %zu, opcode 0x%02x)", op_pos_,
                  static_cast<unsigned>(op_));
    throw_format(label_ + ": " + what + buf);
  }

  const char* take(size_t n) {
    if (n > b_.size() - pos_) fail("truncated pickle");
    const char* p = b_.data() + pos_;
    pos_ += n;
    return p;
  }
  template <typename T>
  T le() {
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  std::string line() {
    const size_t e = b_.find('\n', pos_);
    if (e == std::string::npos) fail("truncated pickle (missing newline)");
    std::string s = b_.substr(pos_, e - pos_);
    pos_ = e + 1;
    if (!s.empty() && s.back() == '\r') s.pop_back();
    return s;
  }
  std::string sized(uint64_t n) { return std::string(take(n), n); }

  PickleRef pop() {
    if (stack_.empty() || (!marks_.empty() && stack_.size() <= marks_.back()))
      fail("stack underflow");
    PickleRef v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  PickleRef& top() {
    if (stack_.empty()) fail("stack underflow");
    return stack_.back();
  }
  std::vector<PickleRef> pop_mark() {
    if (marks_.empty()) fail("no MARK on the stack");
    const size_t m = marks_.back();
    marks_.pop_back();
    std::vector<PickleRef> items(stack_.begin() + static_cast<std::ptrdiff_t>(m), stack_.end());
    stack_.resize(m);
    return items;
  }
  void push(PickleRef v) { stack_.push_back(std::move(v)); }

  // `child` goes inside `parent`: no cycle, the depth bound kept, and the child frozen.
  void adopt(PickleValue& parent, PickleValue& child) {
    if (&parent == &child) fail("a value put inside itself (a cycle)");
    if (child.depth + 1 > kMaxPickleDepth)
      fail("values nested deeper than " + std::to_string(kMaxPickleDepth) + " levels");
    child.contained = true;
    parent.depth = std::max(parent.depth, child.depth + 1);
  }
  // A value about to be changed (APPEND, SETITEMS, BUILD, ...) must not be inside another yet.
  void check_mutable(const PickleValue& v) {
    if (v.contained) fail("changing a " + v.kind_name() + " that is already inside another value");
  }
  PickleRef container(Kind k, std::vector<PickleRef> items) {
    auto t = make(k);
    for (const auto& c : items) adopt(*t, *c);
    t->items = std::move(items);
    return t;
  }
  PickleRef tuple(std::vector<PickleRef> items) {
    return container(Kind::kTuple, std::move(items));
  }
  static PickleRef str(Kind k, std::string s) {
    auto v = make(k);
    v->s = std::move(s);
    return v;
  }
  PickleRef integer(int64_t i) {
    auto v = make(Kind::kInt);
    v->i = i;
    return v;
  }
  // Little-endian two's complement (LONG1/LONG4); beyond 64 bits only an approximate float.
  PickleRef long_bytes(const char* p, size_t n) {
    if (n == 0) return integer(0);
    if (n <= 8) {
      uint64_t u = 0;
      for (size_t k = 0; k < n; ++k)
        u |= static_cast<uint64_t>(static_cast<uint8_t>(p[k])) << (8 * k);
      if (n < 8 && (static_cast<uint8_t>(p[n - 1]) & 0x80)) u |= ~uint64_t{0} << (8 * n);
      return integer(static_cast<int64_t>(u));
    }
    double f = 0;
    for (size_t k = n; k-- > 0;) f = f * 256.0 + static_cast<uint8_t>(p[k]);
    if (static_cast<uint8_t>(p[n - 1]) & 0x80) f -= std::ldexp(1.0, static_cast<int>(8 * n));
    auto v = make(Kind::kFloat);
    v->f = f;
    return v;
  }

  // Calling a global: the few containers we need are materialised, the rest stay inert.
  PickleRef call(const PickleRef& callable, const PickleRef& args) {
    if (callable->kind == Kind::kGlobal) {
      const std::string& q = callable->s;
      if (q == "collections.OrderedDict" || q == "collections.defaultdict" ||
          q == "builtins.dict" || q == "__builtin__.dict") {
        auto d = make(Kind::kDict);
        if (q != "collections.defaultdict" && args->kind == Kind::kTuple && !args->items.empty() &&
            args->items[0]->kind == Kind::kList) {
          for (const auto& kv : args->items[0]->items)
            if (kv->kind == Kind::kTuple && kv->items.size() == 2) {
              adopt(*d, *kv->items[0]);
              adopt(*d, *kv->items[1]);
              d->dict.emplace_back(kv->items[0], kv->items[1]);
            }
        }
        return d;
      }
      if ((q == "builtins.set" || q == "__builtin__.set" || q == "builtins.frozenset") &&
          args->kind == Kind::kTuple) {
        if (!args->items.empty()) return container(Kind::kSet, args->items[0]->items);
        return make(Kind::kSet);
      }
    }
    auto o =
        args->kind == Kind::kTuple ? container(Kind::kObject, args->items) : make(Kind::kObject);
    adopt(*o, *callable);
    o->callable = callable;
    return o;
  }

  void memo_put(uint64_t key) { memo_[key] = top(); }
  PickleRef memo_get(uint64_t key) {
    auto it = memo_.find(key);
    if (it == memo_.end()) fail("memo key " + std::to_string(key) + " was never stored");
    return it->second;
  }

  void set_items(const PickleRef& target, std::vector<PickleRef> kv) {
    if (kv.size() % 2) fail("odd number of items for SETITEMS");
    if (target->kind != Kind::kDict) return;  // an inert object's items are not needed
    check_mutable(*target);
    // String keys replace an earlier equal key, as in Python; an index keeps that linear.
    auto& slot = key_index_[target.get()];
    slot.first = target;  // kept alive: the address stays this dict's
    auto& index = slot.second;
    if (index.empty() && !target->dict.empty())
      for (size_t i = 0; i < target->dict.size(); ++i)
        if (target->dict[i].first->kind == Kind::kString)
          index.emplace(target->dict[i].first->s, i);
    for (size_t k = 0; k < kv.size(); k += 2) {
      adopt(*target, *kv[k]);
      adopt(*target, *kv[k + 1]);
      if (kv[k]->kind == Kind::kString) {
        const auto [it, fresh] = index.emplace(kv[k]->s, target->dict.size());
        if (!fresh) {
          target->dict[it->second].second = kv[k + 1];
          continue;
        }
      }
      target->dict.emplace_back(kv[k], kv[k + 1]);
    }
  }

  void step() {
    switch (op_) {
      case kProto:
        take(1);
        break;
      case kFrame:
        take(8);
        break;
      case kMark:
        marks_.push_back(stack_.size());
        break;
      case kPop:
        pop();
        break;
      case kPopMark:
        pop_mark();
        break;
      case kDup:
        push(top());
        break;
      case kNone:
        push(make(Kind::kNone));
        break;
      case kNewTrue:
      case kNewFalse: {
        auto v = make(Kind::kBool);
        v->b = op_ == kNewTrue;
        push(v);
        break;
      }
      case kBinInt:
        push(integer(le<int32_t>()));
        break;
      case kBinInt1:
        push(integer(le<uint8_t>()));
        break;
      case kBinInt2:
        push(integer(le<uint16_t>()));
        break;
      case kLong1: {
        const uint8_t n = le<uint8_t>();
        push(long_bytes(take(n), n));
        break;
      }
      case kLong4: {
        const int32_t n = le<int32_t>();
        if (n < 0) fail("negative LONG4 size");
        push(long_bytes(take(static_cast<size_t>(n)), static_cast<size_t>(n)));
        break;
      }
      case kInt: {
        const std::string s = line();
        if (s == "00" || s == "01") {
          auto v = make(Kind::kBool);
          v->b = s == "01";
          push(v);
        } else {
          push(integer(std::strtoll(s.c_str(), nullptr, 10)));
        }
        break;
      }
      case kLong: {
        std::string s = line();
        if (!s.empty() && s.back() == 'L') s.pop_back();
        push(integer(std::strtoll(s.c_str(), nullptr, 10)));
        break;
      }
      case kFloat: {
        auto v = make(Kind::kFloat);
        v->f = std::strtod(line().c_str(), nullptr);
        push(v);
        break;
      }
      case kBinFloat: {  // big-endian IEEE double
        const char* p = take(8);
        uint64_t u = 0;
        for (int k = 0; k < 8; ++k) u = (u << 8) | static_cast<uint8_t>(p[k]);
        auto v = make(Kind::kFloat);
        std::memcpy(&v->f, &u, 8);
        push(v);
        break;
      }
      case kBinUnicode:
        push(str(Kind::kString, sized(le<uint32_t>())));
        break;
      case kShortBinUnicode:
        push(str(Kind::kString, sized(le<uint8_t>())));
        break;
      case kBinUnicode8:
        push(str(Kind::kString, sized(le<uint64_t>())));
        break;
      case kUnicode:
        push(str(Kind::kString, line()));
        break;
      case kBinString:
        push(str(Kind::kString, sized(le<uint32_t>())));
        break;
      case kShortBinString:
        push(str(Kind::kString, sized(le<uint8_t>())));
        break;
      case kString: {
        std::string s = line();
        if (s.size() >= 2 && (s[0] == '\'' || s[0] == '"')) s = s.substr(1, s.size() - 2);
        push(str(Kind::kString, s));
        break;
      }
      case kBinBytes:
        push(str(Kind::kBytes, sized(le<uint32_t>())));
        break;
      case kShortBinBytes:
        push(str(Kind::kBytes, sized(le<uint8_t>())));
        break;
      case kBinBytes8:
      case kByteArray8:
        push(str(Kind::kBytes, sized(le<uint64_t>())));
        break;
      case kReadOnlyBuffer:
        break;
      case kEmptyTuple:
        push(tuple({}));
        break;
      case kTuple:
        push(tuple(pop_mark()));
        break;
      case kTuple1: {
        auto a = pop();
        push(tuple({a}));
        break;
      }
      case kTuple2: {
        auto b = pop(), a = pop();
        push(tuple({a, b}));
        break;
      }
      case kTuple3: {
        auto c = pop(), b = pop(), a = pop();
        push(tuple({a, b, c}));
        break;
      }
      case kEmptyList:
        push(make(Kind::kList));
        break;
      case kList:
        push(container(Kind::kList, pop_mark()));
        break;
      case kAppend: {
        auto v = pop();
        if (top()->kind == Kind::kList) {
          check_mutable(*top());
          adopt(*top(), *v);
          top()->items.push_back(v);
        }
        break;
      }
      case kAppends: {
        auto items = pop_mark();
        if (top()->kind == Kind::kList) {
          check_mutable(*top());
          for (const auto& v : items) adopt(*top(), *v);
          top()->items.insert(top()->items.end(), items.begin(), items.end());
        }
        break;
      }
      case kEmptyDict:
        push(make(Kind::kDict));
        break;
      case kDict: {
        auto d = make(Kind::kDict);
        set_items(d, pop_mark());
        push(d);
        break;
      }
      case kSetItem: {
        auto v = pop(), k = pop();
        set_items(top(), {k, v});
        break;
      }
      case kSetItems: {
        auto kv = pop_mark();
        set_items(top(), std::move(kv));
        break;
      }
      case kEmptySet:
        push(make(Kind::kSet));
        break;
      case kAddItems: {
        auto items = pop_mark();
        if (top()->kind == Kind::kSet) {
          check_mutable(*top());
          for (const auto& v : items) adopt(*top(), *v);
          top()->items.insert(top()->items.end(), items.begin(), items.end());
        }
        break;
      }
      case kFrozenSet:
        push(container(Kind::kSet, pop_mark()));
        break;
      case kGlobal: {
        const std::string module = line();
        const std::string name = line();
        push(str(Kind::kGlobal, module + "." + name));
        break;
      }
      case kStackGlobal: {
        auto name = pop(), module = pop();
        if (name->kind != Kind::kString || module->kind != Kind::kString)
          fail("STACK_GLOBAL needs two strings");
        push(str(Kind::kGlobal, module->s + "." + name->s));
        break;
      }
      case kReduce: {
        auto args = pop(), callable = pop();
        push(call(callable, args));
        break;
      }
      case kNewObj: {
        auto args = pop(), cls = pop();
        push(call(cls, args));
        break;
      }
      case kNewObjEx: {
        pop();  // kwargs
        auto args = pop(), cls = pop();
        push(call(cls, args));
        break;
      }
      case kBuild: {
        auto state = pop();
        check_mutable(*top());
        adopt(*top(), *state);
        top()->state = state;  // object state (e.g. OrderedDict._metadata) kept, not applied
        break;
      }
      case kBinPersId: {
        auto pid = pop();
        if (!pl_) fail("persistent id without a loader");
        push(pl_(pid));
        break;
      }
      case kPersId: {
        if (!pl_) fail("persistent id without a loader");
        push(pl_(str(Kind::kString, line())));
        break;
      }
      case kBinPut:
        memo_put(le<uint8_t>());
        break;
      case kLongBinPut:
        memo_put(le<uint32_t>());
        break;
      case kPut:
        memo_put(std::strtoull(line().c_str(), nullptr, 10));
        break;
      case kMemoize:
        memo_put(memo_.size());
        break;
      case kBinGet:
        push(memo_get(le<uint8_t>()));
        break;
      case kLongBinGet:
        push(memo_get(le<uint32_t>()));
        break;
      case kGet:
        push(memo_get(std::strtoull(line().c_str(), nullptr, 10)));
        break;
      default:
        fail("unsupported pickle opcode (not produced by torch.save)");
    }
  }

  const std::string& b_;
  const PersistentLoad& pl_;
  const std::string& label_;
  size_t pos_ = 0, op_pos_ = 0;
  uint8_t op_ = 0;
  std::vector<PickleRef> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, PickleRef> memo_;
  std::unordered_map<const PickleValue*,
                     std::pair<PickleRef, std::unordered_map<std::string, size_t>>>
      key_index_;
};

}  // namespace

PickleRef PickleValue::find(const std::string& key) const {
  if (kind != Kind::kDict) return nullptr;
  for (const auto& [k, v] : dict)
    if (k->kind == Kind::kString && k->s == key) return v;
  return nullptr;
}

std::string PickleValue::kind_name() const {
  switch (kind) {
    case Kind::kNone:
      return "None";
    case Kind::kBool:
      return "bool";
    case Kind::kInt:
      return "int";
    case Kind::kFloat:
      return "float";
    case Kind::kString:
      return "str";
    case Kind::kBytes:
      return "bytes";
    case Kind::kTuple:
      return "tuple";
    case Kind::kList:
      return "list";
    case Kind::kDict:
      return "dict";
    case Kind::kSet:
      return "set";
    case Kind::kGlobal:
      return "global " + s;
    case Kind::kObject:
      return "object " + (callable ? callable->s : std::string("?"));
    case Kind::kOpaque:
      return "opaque";
  }
  return "?";
}

PickleRef unpickle(const std::string& bytes, const PersistentLoad& persistent_load,
                   const std::string& label) {
  if (bytes.size() > kMaxPickleBytes)
    throw_format(label + ": the pickle is " + std::to_string(bytes.size()) +
                 " bytes, more than the " + std::to_string(kMaxPickleBytes >> 20) +
                 " MiB allowed (docs/reliability.md)");
  return Machine(bytes, persistent_load, label).run();
}

PickleRef pickle_int(int64_t v) {
  auto r = make(Kind::kInt);
  r->i = v;
  return r;
}

}  // namespace stmc::io
