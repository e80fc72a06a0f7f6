#pragma once
/// The outcome of a computation that can fail numerically (a singular covariance, motion that
/// does not constrain an estimate): the value, or the reason there is none. Such failures are
/// returned and handled by the caller; contract violations abort (ensure.hpp) and I/O errors
/// throw (CONTRIBUTING.md).
#include <string>
#include <utility>
#include <variant>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano {

/// Why there is no value: one line, for a log or an error message.
struct Failure {
  std::string reason;
};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}            // NOLINT: implicit, like std::optional
  Result(Failure failure) : v_(std::move(failure)) {}  // NOLINT

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  /// Contract: ok().
  const T& value() const& {
    UKFPANO_ENSURE(ok());
    return std::get<0>(v_);
  }
  T&& value() && {
    UKFPANO_ENSURE(ok());
    return std::get<0>(std::move(v_));
  }
  const T& operator*() const& { return value(); }
  const T* operator->() const { return &value(); }

  /// Contract: !ok().
  const std::string& reason() const {
    UKFPANO_ENSURE(!ok());
    return std::get<1>(v_).reason;
  }

 private:
  std::variant<T, Failure> v_;
};

/// A step that yields no value, only success or the reason it failed.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Failure failure) : failure_(std::move(failure)), ok_(false) {}  // NOLINT

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  /// Contract: !ok().
  const std::string& reason() const {
    UKFPANO_ENSURE(!ok_);
    return failure_.reason;
  }

 private:
  Failure failure_;
  bool ok_ = true;
};
using Status = Result<void>;

}  // namespace ukfpano
