// The non-executing unpickler: a stack machine over Python's pickle opcodes (protocols 2–5,
// Lib/pickletools.py documents each one), with torch's rebuild functions interpreted.
#include "io/detail/pickle.h"

#include <cstdio>
#include <cstring>
#include <unordered_map>
#include <utility>

#include "core/error.h"

namespace mp::io::detail {
namespace {

constexpr int kHighestProtocol = 5;

std::string opcode_name(uint8_t op) {
  char buf[32];
  if (op >= 0x20 && op < 0x7f) {
    std::snprintf(buf, sizeof(buf), "0x%02x ('%c')", op, op);
  } else {
    std::snprintf(buf, sizeof(buf), "0x%02x", op);
  }
  return buf;
}

class Machine {
 public:
  Machine(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  PickleGraph run() {
    while (true) {
      op_start_ = pos_;
      if (pos_ >= size_) fail("truncated: no STOP opcode");
      const uint8_t op = data_[pos_++];
      if (op == '.') {  // STOP
        graph_.root = pop();
        return std::move(graph_);
      }
      execute(op);
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error::bad_input("pickle: " + what + " at byte " + std::to_string(op_start_));
  }

  void need(size_t n) const {
    if (n > size_ - pos_) fail("truncated data");
  }
  uint64_t little_endian(size_t n) {
    need(n);
    uint64_t value = 0;
    for (size_t i = 0; i < n; ++i) value |= static_cast<uint64_t>(data_[pos_ + i]) << (8 * i);
    pos_ += n;
    return value;
  }
  std::string take(uint64_t n) {
    if (n > size_ - pos_) fail("truncated data (length " + std::to_string(n) + ")");
    std::string out(reinterpret_cast<const char*>(data_ + pos_), static_cast<size_t>(n));
    pos_ += static_cast<size_t>(n);
    return out;
  }
  std::string line() {
    const size_t start = pos_;
    while (pos_ < size_ && data_[pos_] != '\n') ++pos_;
    if (pos_ >= size_) fail("truncated data (unterminated line)");
    std::string out(reinterpret_cast<const char*>(data_ + start), pos_ - start);
    ++pos_;
    return out;
  }
  // Two's-complement little-endian integer of n bytes (LONG1/LONG4), at most 64 bits.
  int64_t long_bytes(uint64_t n) {
    if (n > 8) fail("integer wider than 64 bits (" + std::to_string(n) + " bytes)");
    if (n == 0) return 0;
    uint64_t value = little_endian(static_cast<size_t>(n));
    if (n < 8 && (value >> (8 * n - 1)) & 1) value |= ~uint64_t{0} << (8 * n);
    int64_t out;
    std::memcpy(&out, &value, sizeof(out));
    return out;
  }

  PickleRef add(PickleValue value) {
    graph_.values.push_back(std::move(value));
    return static_cast<PickleRef>(graph_.values.size() - 1);
  }
  PickleRef add_kind(PickleKind kind) {
    PickleValue value;
    value.kind = kind;
    return add(std::move(value));
  }
  void push(PickleRef ref) { stack_.push_back(ref); }
  size_t floor() const { return marks_.empty() ? 0 : marks_.back(); }
  PickleRef pop() {
    if (stack_.size() <= floor()) fail("stack underflow");
    const PickleRef ref = stack_.back();
    stack_.pop_back();
    return ref;
  }
  PickleRef top() const {
    if (stack_.size() <= floor()) fail("stack underflow");
    return stack_.back();
  }
  std::vector<PickleRef> pop_to_mark() {
    if (marks_.empty()) fail("no MARK on the stack");
    const size_t mark = marks_.back();
    marks_.pop_back();
    std::vector<PickleRef> items(stack_.begin() + static_cast<std::ptrdiff_t>(mark), stack_.end());
    stack_.resize(mark);
    return items;
  }
  PickleValue& value(PickleRef ref) { return graph_.values[static_cast<size_t>(ref)]; }
  PickleKind kind(PickleRef ref) const { return graph_.values[static_cast<size_t>(ref)].kind; }

  void memo_put(uint64_t index) { memo_[index] = top(); }
  void memo_get(uint64_t index) {
    const auto it = memo_.find(index);
    if (it == memo_.end()) fail("memo key " + std::to_string(index) + " not defined");
    push(it->second);
  }

  void push_int(int64_t v) {
    PickleValue value;
    value.kind = PickleKind::kInt;
    value.integer = v;
    push(add(std::move(value)));
  }
  void push_text(PickleKind k, std::string text) {
    PickleValue value;
    value.kind = k;
    value.text = std::move(text);
    push(add(std::move(value)));
  }
  void push_container(PickleKind k, std::vector<PickleRef> items) {
    PickleValue value;
    value.kind = k;
    value.items = std::move(items);
    push(add(std::move(value)));
  }
  void push_global(const std::string& module, const std::string& name) {
    push_text(PickleKind::kGlobal, module + "." + name);
  }

  // Adds items to the list (or set) under them; opaque objects (list subclasses) absorb them.
  void extend(PickleKind want, const std::vector<PickleRef>& items) {
    const PickleRef target = top();
    if (kind(target) == PickleKind::kObject) return;
    if (kind(target) != want) fail("cannot add items to a " + describe(graph_, target));
    auto& list = value(target).items;
    list.insert(list.end(), items.begin(), items.end());
  }
  void set_items(const std::vector<PickleRef>& items) {
    if (items.size() % 2 != 0) fail("odd number of SETITEMS values");
    const PickleRef target = top();
    if (kind(target) == PickleKind::kObject) return;  // dict subclass (e.g. AttributeDict)
    if (kind(target) != PickleKind::kDict)
      fail("cannot set items on a " + describe(graph_, target));
    auto& dict = value(target).items;
    dict.insert(dict.end(), items.begin(), items.end());
  }

  int64_t as_int(PickleRef ref, const char* what) {
    if (kind(ref) != PickleKind::kInt && kind(ref) != PickleKind::kBool) {
      fail(std::string(what) + ": expected an int, found " + describe(graph_, ref));
    }
    return value(ref).integer;
  }
  std::vector<int64_t> as_int_tuple(PickleRef ref, const char* what) {
    if (kind(ref) != PickleKind::kTuple && kind(ref) != PickleKind::kList) {
      fail(std::string(what) + ": expected a tuple of ints, found " + describe(graph_, ref));
    }
    std::vector<int64_t> out;
    const auto items = value(ref).items;
    for (PickleRef item : items) out.push_back(as_int(item, what));
    return out;
  }
  std::vector<PickleRef> tuple_items(PickleRef ref, const char* what) {
    if (kind(ref) != PickleKind::kTuple) {
      fail(std::string(what) + ": expected an argument tuple, found " + describe(graph_, ref));
    }
    return value(ref).items;
  }

  PickleRef rebuild_tensor(const std::vector<PickleRef>& args, const char* what) {
    if (args.size() < 4) fail(std::string(what) + ": expected at least 4 arguments");
    if (kind(args[0]) != PickleKind::kStorage) {
      fail(std::string(what) + ": expected a storage, found " + describe(graph_, args[0]));
    }
    PickleValue tensor;
    tensor.kind = PickleKind::kTensor;
    tensor.tensor.storage = args[0];
    tensor.tensor.offset = as_int(args[1], what);
    tensor.tensor.sizes = as_int_tuple(args[2], what);
    tensor.tensor.strides = as_int_tuple(args[3], what);
    if (tensor.tensor.sizes.size() != tensor.tensor.strides.size()) {
      fail(std::string(what) + ": size and stride differ in length");
    }
    return add(std::move(tensor));
  }

  // Interprets the known callables; anything else becomes an opaque object.
  PickleRef reduce(PickleRef callable, PickleRef args_ref, int depth = 0) {
    const auto args = tuple_items(args_ref, "REDUCE");
    const std::string name =
        kind(callable) == PickleKind::kGlobal ? value(callable).text : std::string();
    if (name == "torch._utils._rebuild_tensor_v2" || name == "torch._utils._rebuild_tensor") {
      return rebuild_tensor(args, name.c_str());
    }
    if (name == "torch._utils._rebuild_parameter" ||
        name == "torch._utils._rebuild_parameter_with_state" ||
        name == "torch.jit._pickle.restore_type_tag" ||
        name.rfind("torch.jit._pickle.build_", 0) == 0) {
      // Parameter wrappers and LibTorch's type tags return their first argument unchanged.
      if (args.empty()) fail(name + ": expected an argument");
      return args[0];
    }
    if (name == "torch._tensor._rebuild_from_type_v2") {
      // (func, type, args, state): a tensor subclass; the tensor is func(*args).
      if (args.size() < 3 || depth > 0) fail(name + ": unexpected arguments");
      return reduce(args[0], args[2], depth + 1);
    }
    if (name == "collections.OrderedDict" || name == "builtins.dict") {
      PickleValue dict;
      dict.kind = PickleKind::kDict;
      if (!args.empty()) {
        // OrderedDict([(key, value), ...]).
        const PickleKind k = kind(args[0]);
        if (k != PickleKind::kList && k != PickleKind::kTuple)
          fail(name + ": unexpected arguments");
        for (PickleRef pair : value(args[0]).items) {
          if (kind(pair) != PickleKind::kTuple || value(pair).items.size() != 2) {
            fail(name + ": expected (key, value) pairs");
          }
          dict.items.push_back(value(pair).items[0]);
          dict.items.push_back(value(pair).items[1]);
        }
      }
      return add(std::move(dict));
    }
    PickleValue object;
    object.kind = PickleKind::kObject;
    object.text = name.empty() ? "(call of " + describe(graph_, callable) + ")" : name;
    object.items = args;
    return add(std::move(object));
  }

  PickleRef persistent_load(PickleRef pid) {
    const char* what = "persistent id";
    if (kind(pid) != PickleKind::kTuple) fail("unsupported persistent id " + describe(graph_, pid));
    const auto items = value(pid).items;
    if (items.size() != 5 || kind(items[0]) != PickleKind::kString ||
        value(items[0]).text != "storage") {
      fail("unsupported persistent id (expected ('storage', type, key, location, numel))");
    }
    if (kind(items[1]) != PickleKind::kGlobal) fail("persistent id: storage type is not a global");
    const std::string type = value(items[1]).text;
    if (type.rfind("torch.", 0) != 0) fail("persistent id: unsupported storage type " + type);
    for (int i : {2, 3}) {
      if (kind(items[i]) != PickleKind::kString) fail("persistent id: expected a string");
    }
    PickleValue storage;
    storage.kind = PickleKind::kStorage;
    storage.storage.type = type.substr(6);
    storage.storage.key = value(items[2]).text;
    storage.storage.location = value(items[3]).text;
    storage.storage.numel = as_int(items[4], what);
    if (storage.storage.numel < 0) fail("persistent id: negative element count");
    return add(std::move(storage));
  }

  void execute(uint8_t op) {
    switch (op) {
      case 0x80: {  // PROTO
        need(1);
        const int protocol = data_[pos_++];
        if (protocol > kHighestProtocol)
          fail("unsupported pickle protocol " + std::to_string(protocol));
        break;
      }
      case 0x95:  // FRAME: framing is only a read-ahead hint
        little_endian(8);
        break;
      case '(':  // MARK
        marks_.push_back(stack_.size());
        break;
      case '0':  // POP
        if (stack_.size() > floor()) {
          stack_.pop_back();
        } else {
          pop_to_mark();
        }
        break;
      case '1':  // POP_MARK
        pop_to_mark();
        break;
      case '2':  // DUP
        push(top());
        break;
      case 'N':
        push(add_kind(PickleKind::kNone));
        break;
      case 0x88:    // NEWTRUE
      case 0x89: {  // NEWFALSE
        PickleValue value;
        value.kind = PickleKind::kBool;
        value.integer = op == 0x88 ? 1 : 0;
        push(add(std::move(value)));
        break;
      }
      case 'J': {  // BININT
        const auto raw = static_cast<uint32_t>(little_endian(4));
        int32_t v;
        std::memcpy(&v, &raw, sizeof(v));
        push_int(v);
        break;
      }
      case 'K':  // BININT1
        push_int(static_cast<int64_t>(little_endian(1)));
        break;
      case 'M':  // BININT2
        push_int(static_cast<int64_t>(little_endian(2)));
        break;
      case 0x8a:  // LONG1
        push_int(long_bytes(little_endian(1)));
        break;
      case 0x8b:  // LONG4
        push_int(long_bytes(little_endian(4)));
        break;
      case 'G': {  // BINFLOAT, big-endian IEEE 754 double
        need(8);
        uint64_t raw = 0;
        for (int i = 0; i < 8; ++i) raw = (raw << 8) | data_[pos_ + static_cast<size_t>(i)];
        pos_ += 8;
        PickleValue value;
        value.kind = PickleKind::kFloat;
        std::memcpy(&value.real, &raw, sizeof(raw));
        push(add(std::move(value)));
        break;
      }
      case 'X':  // BINUNICODE
        push_text(PickleKind::kString, take(little_endian(4)));
        break;
      case 0x8c:  // SHORT_BINUNICODE
        push_text(PickleKind::kString, take(little_endian(1)));
        break;
      case 0x8d:  // BINUNICODE8
        push_text(PickleKind::kString, take(little_endian(8)));
        break;
      case 'T': {  // BINSTRING (Python 2 str), signed 4-byte length
        const auto n = static_cast<uint32_t>(little_endian(4));
        if (n > 0x7fffffffu) fail("negative string length");
        push_text(PickleKind::kString, take(n));
        break;
      }
      case 'U':  // SHORT_BINSTRING
        push_text(PickleKind::kString, take(little_endian(1)));
        break;
      case 'B':  // BINBYTES
        push_text(PickleKind::kBytes, take(little_endian(4)));
        break;
      case 'C':  // SHORT_BINBYTES
        push_text(PickleKind::kBytes, take(little_endian(1)));
        break;
      case 0x8e:  // BINBYTES8
      case 0x96:  // BYTEARRAY8
        push_text(PickleKind::kBytes, take(little_endian(8)));
        break;
      case ')':  // EMPTY_TUPLE
        push_container(PickleKind::kTuple, {});
        break;
      case 't':  // TUPLE
        push_container(PickleKind::kTuple, pop_to_mark());
        break;
      case 0x85:    // TUPLE1
      case 0x86:    // TUPLE2
      case 0x87: {  // TUPLE3
        const size_t n = static_cast<size_t>(op - 0x84);
        std::vector<PickleRef> items(n);
        for (size_t i = n; i-- > 0;) items[i] = pop();
        push_container(PickleKind::kTuple, std::move(items));
        break;
      }
      case ']':  // EMPTY_LIST
        push_container(PickleKind::kList, {});
        break;
      case 'l':  // LIST
        push_container(PickleKind::kList, pop_to_mark());
        break;
      case 'a': {  // APPEND
        const PickleRef item = pop();
        extend(PickleKind::kList, {item});
        break;
      }
      case 'e':  // APPENDS
        extend(PickleKind::kList, pop_to_mark());
        break;
      case '}':  // EMPTY_DICT
        push_container(PickleKind::kDict, {});
        break;
      case 'd':  // DICT
        push_container(PickleKind::kDict, {});
        set_items_from_mark();
        break;
      case 's': {  // SETITEM
        const PickleRef v = pop();
        const PickleRef k = pop();
        set_items({k, v});
        break;
      }
      case 'u':  // SETITEMS
        set_items(pop_to_mark());
        break;
      case 0x8f:  // EMPTY_SET
        push_container(PickleKind::kSet, {});
        break;
      case 0x90:  // ADDITEMS
        extend(PickleKind::kSet, pop_to_mark());
        break;
      case 0x91:  // FROZENSET
        push_container(PickleKind::kSet, pop_to_mark());
        break;
      case 'c': {  // GLOBAL "module\nname\n"
        const std::string module = line();
        const std::string name = line();
        push_global(module, name);
        break;
      }
      case 0x93: {  // STACK_GLOBAL
        const PickleRef name = pop();
        const PickleRef module = pop();
        if (kind(name) != PickleKind::kString || kind(module) != PickleKind::kString) {
          fail("STACK_GLOBAL: expected two strings");
        }
        push_global(value(module).text, value(name).text);
        break;
      }
      case 'R': {  // REDUCE
        const PickleRef args = pop();
        const PickleRef callable = pop();
        push(reduce(callable, args));
        break;
      }
      case 0x81:                // NEWOBJ: cls.__new__(cls, *args)
      case 0x92: {              // NEWOBJ_EX: cls.__new__(cls, *args, **kwargs)
        if (op == 0x92) pop();  // kwargs
        const PickleRef args = pop();
        const PickleRef cls = pop();
        PickleValue object;
        object.kind = PickleKind::kObject;
        object.text = kind(cls) == PickleKind::kGlobal ? value(cls).text : describe(graph_, cls);
        object.items = tuple_items(args, "NEWOBJ");
        push(add(std::move(object)));
        break;
      }
      case 'b':  // BUILD: the state (OrderedDict's _metadata, object attributes) is not needed
        pop();
        top();
        break;
      case 'Q':  // BINPERSID
        push(persistent_load(pop()));
        break;
      case 'q':  // BINPUT
        memo_put(little_endian(1));
        break;
      case 'r':  // LONG_BINPUT
        memo_put(little_endian(4));
        break;
      case 0x94:  // MEMOIZE
        memo_put(memo_.size());
        break;
      case 'h':  // BINGET
        memo_get(little_endian(1));
        break;
      case 'j':  // LONG_BINGET
        memo_get(little_endian(4));
        break;
      case 'p':  // PUT (text index)
        memo_put(text_index());
        break;
      case 'g':  // GET (text index)
        memo_get(text_index());
        break;
      default:
        fail("unsupported opcode " + opcode_name(op));
    }
  }

  void set_items_from_mark() {
    // DICT: the new empty dict was pushed above the mark's items; move them into it.
    const PickleRef dict = pop();
    auto items = pop_to_mark();
    push(dict);
    set_items(items);
  }

  uint64_t text_index() {
    const std::string text = line();
    if (text.empty() || text.size() > 10) fail("bad memo index");
    uint64_t index = 0;
    for (char ch : text) {
      if (ch < '0' || ch > '9') fail("bad memo index");
      index = index * 10 + static_cast<uint64_t>(ch - '0');
    }
    return index;
  }

  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  size_t op_start_ = 0;
  PickleGraph graph_;
  std::vector<PickleRef> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, PickleRef> memo_;
};

}  // namespace

std::string describe(const PickleGraph& graph, PickleRef ref) {
  if (ref < 0 || static_cast<size_t>(ref) >= graph.values.size()) return "nothing";
  const PickleValue& value = graph.at(ref);
  switch (value.kind) {
    case PickleKind::kNone:
      return "None";
    case PickleKind::kBool:
      return "bool";
    case PickleKind::kInt:
      return "int";
    case PickleKind::kFloat:
      return "float";
    case PickleKind::kString:
      return "str";
    case PickleKind::kBytes:
      return "bytes";
    case PickleKind::kTuple:
      return "tuple";
    case PickleKind::kList:
      return "list";
    case PickleKind::kSet:
      return "set";
    case PickleKind::kDict:
      return "dict";
    case PickleKind::kGlobal:
      return "global " + value.text;
    case PickleKind::kStorage:
      return "storage";
    case PickleKind::kTensor:
      return "tensor";
    case PickleKind::kObject:
      return "object " + value.text;
  }
  return "unknown";
}

PickleGraph unpickle(const uint8_t* data, size_t size) { return Machine(data, size).run(); }

}  // namespace mp::io::detail
