// Errors as values: every public entry point that can fail on user input returns
// Result<T>. The message is one line, names the file and the problem.
#pragma once
#include <stdexcept>
#include <type_traits>
#include <string>
#include <utility>
#include <variant>

namespace hord {

struct Error {
  std::string message;
};

// Thrown only inside the library; public functions catch it and return Result.
struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}                 // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}             // NOLINT
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const T& value() const& { return std::get<0>(v_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  const std::string& error() const { return std::get<1>(v_).message; }

 private:
  std::variant<T, Error> v_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error.message)), failed_(true) {}  // NOLINT
  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const std::string& error() const { return error_; }

 private:
  std::string error_;
  bool failed_ = false;
};

template <class T>
struct is_result : std::false_type {};
template <class T>
struct is_result<Result<T>> : std::true_type {};

// Result type of catch_failure: f's own Result, or Result<f's return type>.
template <class R>
using as_result_t = std::conditional_t<is_result<R>::value, R, Result<R>>;

// Runs f(), turning a thrown Failure (or std::bad_alloc, or any std::exception)
// into an Error with the given context prefix ("context: what").
template <class F>
auto catch_failure(const std::string& context, F&& f) -> as_result_t<decltype(f())> {
  using R = decltype(f());
  try {
    if constexpr (std::is_void_v<R>) {
      f();
      return {};
    } else {
      return f();
    }
  } catch (const std::bad_alloc&) {
    return Error{context + ": out of memory"};
  } catch (const std::exception& e) {
    return Error{context.empty() ? std::string(e.what()) : context + ": " + e.what()};
  }
}

}  // namespace hord
