// Bad input is reported as a value, not thrown through callers: Expected<T> holds either the result
// or an Error whose message names the file, line, frame or marker at fault.
#pragma once

#include <cassert>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace facewarp {

struct Error {
  std::string message;
};

// Thrown only inside a stage's implementation and caught at its public entry point.
class DataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <class T>
class Expected {
 public:
  Expected(T value) : state_(std::move(value)) {}
  Expected(Error error) : state_(std::move(error)) {}

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() {
    if (!ok()) throw std::logic_error("Expected::value() on an error: " + error().message);
    return std::get<0>(state_);
  }
  const T& value() const {
    if (!ok()) throw std::logic_error("Expected::value() on an error: " + error().message);
    return std::get<0>(state_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() { return value(); }
  const T& operator*() const { return value(); }
  const Error& error() const { return std::get<1>(state_); }

 private:
  std::variant<T, Error> state_;
};

// Runs body() and turns a DataError into an Error value.
template <class Body>
auto catch_data_errors(Body&& body) -> Expected<decltype(body())> {
  try {
    return body();
  } catch (const DataError& e) {
    return Error{e.what()};
  }
}

}  // namespace facewarp
