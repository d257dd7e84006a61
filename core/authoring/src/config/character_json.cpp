// Reading a character configuration: the strict JSON tree (guff/base/json_reader.h) mapped onto
// the protobuf message through its descriptor (guff/config/character.h states the rules).
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

#include "guff/base/json.h"
#include "guff/base/json_reader.h"
#include "guff/base/suggest.h"
#include "guff/config/character.h"

namespace guff::config {
namespace {

namespace pb = google::protobuf;

// Reflection::SetT and AddT share this signature for each field type T.
template <class T>
using Setter = void (pb::Reflection::*)(pb::Message*, const pb::FieldDescriptor*, T) const;
using Type = JsonValue::Type;

std::string quoted(std::string_view s) {
  std::string out;
  append_json_string(out, s);
  return out;
}

std::string child(const std::string& path, std::string_view field) {
  return path.empty() ? std::string(field) : path + "." + std::string(field);
}
std::string item(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }

class MessageReader {
 public:
  MessageReader(std::vector<FieldError>& errors, FieldPositions* positions) : errors_(errors), positions_(positions) {}

  void message(const JsonValue& v, pb::Message& out, const std::string& path) {
    note(path, v);
    const pb::Descriptor* d = out.GetDescriptor();
    if (v.type != Type::kObject) {
      fail(path, v, "expected an object (a " + d->full_name() + "), got " + describe_json(v));
      return;
    }
    std::vector<const JsonMember*> oneof_set(size_t(d->oneof_decl_count()), nullptr);
    for (const JsonMember& m : v.members) {
      const pb::FieldDescriptor* f = d->FindFieldByName(m.key);
      if (f == nullptr) {
        std::vector<std::string_view> names;
        for (int i = 0; i < d->field_count(); ++i) names.emplace_back(d->field(i)->name());
        errors_.push_back({path, "unknown field " + quoted(m.key) + did_you_mean(m.key, names), m.line, m.column});
        continue;
      }
      if (const pb::OneofDescriptor* o = f->containing_oneof()) {
        const JsonMember*& first = oneof_set[size_t(o->index())];
        if (first != nullptr) {
          errors_.push_back({child(path, m.key),
                             "only one of " + oneof_members(o) + " may be set (" + quoted(first->key) +
                                 " is, at line " + std::to_string(first->line) + ")",
                             m.line, m.column});
          continue;
        }
        first = &m;
      }
      field(m.value, out, f, child(path, m.key));
    }
  }

 private:
  static std::string oneof_members(const pb::OneofDescriptor* o) {
    std::string s;
    for (int i = 0; i < o->field_count(); ++i)
      s += (i == 0 ? "" : i + 1 == o->field_count() ? " and " : ", ") + o->field(i)->name();
    return s;
  }

  void note(const std::string& path, const JsonValue& v) {
    if (positions_) (*positions_)[path] = FieldPosition{v.line, v.column};
  }
  void fail(const std::string& path, const JsonValue& v, std::string message) {
    errors_.push_back({path, std::move(message), v.line, v.column});
  }

  void field(const JsonValue& v, pb::Message& out, const pb::FieldDescriptor* f, const std::string& path) {
    note(path, v);
    if (v.type == Type::kNull) {
      fail(path, v, "null is not a value here (leave the field out for its default)");
      return;
    }
    if (f->is_map()) {
      fail(path, v, "map fields are not supported");
      return;
    }
    if (!f->is_repeated()) {
      singular(v, out, f, path, false);
      return;
    }
    if (v.type != Type::kArray) {
      fail(path, v, "expected an array, got " + describe_json(v));
      return;
    }
    for (size_t i = 0; i < v.items.size(); ++i) {
      note(item(path, i), v.items[i]);
      if (v.items[i].type == Type::kNull) fail(item(path, i), v.items[i], "null is not a value here");
      else singular(v.items[i], out, f, item(path, i), true);
    }
  }

  // One value of field f (an element when `add`).
  void singular(const JsonValue& v, pb::Message& out, const pb::FieldDescriptor* f, const std::string& path, bool add) {
    const pb::Reflection* r = out.GetReflection();
    using C = pb::FieldDescriptor::CppType;
    // Stores x in f: appended to the repeated field when `add`, else set.
    const auto store = [&]<class T>(Setter<T> set, Setter<T> append, std::type_identity_t<T> x) {
      (r->*(add ? append : set))(&out, f, std::move(x));
    };
    switch (f->cpp_type()) {
      case C::CPPTYPE_MESSAGE: message(v, add ? *r->AddMessage(&out, f) : *r->MutableMessage(&out, f), path); return;
      case C::CPPTYPE_STRING:
        if (f->type() == pb::FieldDescriptor::TYPE_BYTES) return fail(path, v, "bytes fields are not supported");
        if (v.type != Type::kString) return fail(path, v, "expected a string, got " + describe_json(v));
        store(&pb::Reflection::SetString, &pb::Reflection::AddString, v.text);
        return;
      case C::CPPTYPE_BOOL:
        if (v.type != Type::kBool) return fail(path, v, "expected true or false, got " + describe_json(v));
        store(&pb::Reflection::SetBool, &pb::Reflection::AddBool, v.boolean);
        return;
      case C::CPPTYPE_ENUM: {
        const pb::EnumDescriptor* e = f->enum_type();
        std::vector<std::string_view> names;
        std::string list;
        for (int i = 0; i < e->value_count(); ++i) {
          names.emplace_back(e->value(i)->name());
          list += (i ? ", " : "") + e->value(i)->name();
        }
        if (v.type != Type::kString)
          return fail(path, v, "expected the name of a " + e->name() + " (" + list + "), got " + describe_json(v));
        const pb::EnumValueDescriptor* value = e->FindValueByName(v.text);
        if (value == nullptr) {
          const std::string hint = did_you_mean(v.text, names);
          return fail(path, v,
                      "unknown " + e->name() + " " + quoted(v.text) + (hint.empty() ? " (one of " + list + ")" : hint));
        }
        store(&pb::Reflection::SetEnumValue, &pb::Reflection::AddEnumValue, value->number());
        return;
      }
      case C::CPPTYPE_DOUBLE:
      case C::CPPTYPE_FLOAT: {
        if (v.type != Type::kNumber) return fail(path, v, "expected a number, got " + describe_json(v));
        if (f->cpp_type() == C::CPPTYPE_DOUBLE) {
          store(&pb::Reflection::SetDouble, &pb::Reflection::AddDouble, v.number);
          return;
        }
        if (std::fabs(v.number) > static_cast<double>(std::numeric_limits<float>::max()))
          return fail(path, v, "out of range for a float, got " + v.text);
        const auto x = static_cast<float>(v.number);
        store(&pb::Reflection::SetFloat, &pb::Reflection::AddFloat, x);
        return;
      }
      case C::CPPTYPE_INT32:
      case C::CPPTYPE_INT64: {
        const bool wide = f->cpp_type() == C::CPPTYPE_INT64;
        const int64_t lo = wide ? std::numeric_limits<int64_t>::min() : std::numeric_limits<int32_t>::min();
        const int64_t hi = wide ? std::numeric_limits<int64_t>::max() : std::numeric_limits<int32_t>::max();
        int64_t n = 0;
        if (!integer_ok(json_integer(v, lo, hi, n), v, path, std::to_string(lo), std::to_string(hi))) return;
        if (wide) store(&pb::Reflection::SetInt64, &pb::Reflection::AddInt64, n);
        else store(&pb::Reflection::SetInt32, &pb::Reflection::AddInt32, static_cast<int32_t>(n));  // in range
        return;
      }
      case C::CPPTYPE_UINT32:
      case C::CPPTYPE_UINT64: {
        const bool wide = f->cpp_type() == C::CPPTYPE_UINT64;
        const uint64_t hi = wide ? std::numeric_limits<uint64_t>::max() : std::numeric_limits<uint32_t>::max();
        uint64_t n = 0;
        if (!integer_ok(json_unsigned(v, hi, n), v, path, "0", std::to_string(hi))) return;
        if (wide) store(&pb::Reflection::SetUInt64, &pb::Reflection::AddUInt64, n);
        else store(&pb::Reflection::SetUInt32, &pb::Reflection::AddUInt32, static_cast<uint32_t>(n));  // in range
        return;
      }
    }
  }

  bool integer_ok(JsonInteger status, const JsonValue& v, const std::string& path, const std::string& lo,
                  const std::string& hi) {
    switch (status) {
      case JsonInteger::kOk: return true;
      case JsonInteger::kNotANumber: fail(path, v, "expected an integer, got " + describe_json(v)); return false;
      case JsonInteger::kNotAnInteger:
        fail(path, v, "expected an integer (digits only, no fraction or exponent), got " + v.text);
        return false;
      case JsonInteger::kOutOfRange:
        fail(path, v, "must be an integer in [" + lo + ", " + hi + "], got " + v.text);
        return false;
    }
    return false;
  }

  std::vector<FieldError>& errors_;
  FieldPositions* positions_;
};

// "sequences[2].name" -> "sequences[2]" -> "sequences" -> "".
std::string parent_path(const std::string& path) {
  if (!path.empty() && path.back() == ']') return path.substr(0, path.rfind('['));
  const size_t dot = path.rfind('.');
  return dot == std::string::npos ? std::string() : path.substr(0, dot);
}

}  // namespace

std::string FieldError::located(std::string_view file) const {
  return Error{std::string(file), line, column, to_string()}.to_string();
}

void locate(std::vector<FieldError>& errors, const FieldPositions& positions) {
  for (FieldError& e : errors) {
    if (e.line > 0) continue;
    for (std::string p = e.path;; p = parent_path(p)) {
      if (const auto it = positions.find(p); it != positions.end()) {
        e.line = it->second.line;
        e.column = it->second.column;
        break;
      }
      if (p.empty()) break;
    }
  }
}

Error field_errors_to_error(const std::string& file, const std::vector<FieldError>& errors) {
  if (errors.empty()) return Error{file, 0, 0, "invalid configuration"};
  std::string text = errors.front().to_string();
  for (size_t i = 1; i < errors.size(); ++i) text += "\n" + errors[i].located(file);
  return Error{file, errors.front().line, errors.front().column, text};
}

std::vector<FieldError> parse_character_json(std::string_view json, v1::Character& out, FieldPositions* positions) {
  out.Clear();
  if (positions) positions->clear();
  std::string error_path;
  auto doc = read_json(json, "", {}, &error_path);
  if (!doc.ok()) return {FieldError{error_path, doc.error().message, doc.error().line, doc.error().column}};
  std::vector<FieldError> errors;
  MessageReader(errors, positions).message(*doc, out, "");
  if (!errors.empty()) out.Clear();
  return errors;
}

}  // namespace guff::config
