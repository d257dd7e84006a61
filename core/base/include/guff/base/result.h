#pragma once
// Result<T>: the value of a loading step or the error that stopped it.
//
// Errors have three tiers in Guff (see docs/conventions.md): loading returns a Result with a
// message a person can act on; runtime jobs return bool from validate(); invariants are asserts.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace guff {

// A problem at a place in a text file. line and column are 1-based; 0 means "not known".
struct Error {
  std::string file;  // the name the caller gave (usually the path as typed)
  int line = 0;
  int column = 0;
  std::string message;  // what was expected or what is wrong, without the location

  // "file:line:col: message" (parts that are not known are left out).
  std::string to_string() const;
};

// A problem that does not stop loading (the file is used as Doom would use it) but that a person
// should see. Same fields and text form as Error; loaders that can warn return them in a
// `warnings` list next to their result.
struct Warning {
  std::string file;
  int line = 0;
  int column = 0;
  std::string message;

  std::string to_string() const { return Error{file, line, column, message}.to_string(); }
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit on purpose
  Result(Error error) : v_(std::move(error)) {}  // NOLINT: implicit on purpose

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const {
    assert(!ok());
    return std::get<1>(v_);
  }

 private:
  std::variant<T, Error> v_;
};

}  // namespace guff
