#pragma once
// Two kinds of failure, kept apart (Drake style):
//  - InputError: the user's file, config or command line is wrong. The message names the
//    file, the field or frame, and what was expected; commands print it on one line and
//    exit non-zero.
//  - InternalError: a broken invariant inside fingertrack (a bug), raised by FT_ASSERT.
#include <sstream>
#include <stdexcept>
#include <string>

namespace fingertrack::core {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InputError : public Error {
 public:
  // `where` is the file (optionally with ":line" or a dataset path), `what` the problem.
  InputError(const std::string& where, const std::string& what)
      : Error(where.empty() ? what : where + ": " + what), where_(where) {}
  const std::string& where() const { return where_; }

 private:
  std::string where_;
};

class InternalError : public Error {
 public:
  using Error::Error;
};

// A message made fit for one terminal line: bytes from a file (a C3D label, a broken
// header) may hold control characters, shown as \xNN; a multi-line message (a libtorch
// error with its backtrace) keeps its first line and says how many it dropped.
std::string one_line_message(const std::string& message);

namespace detail {
[[noreturn]] void throw_internal(const char* expr, const char* file, int line,
                                 const std::string& msg);
template <typename... Args>
std::string concat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}
}  // namespace detail

}  // namespace fingertrack::core

// Internal invariant; failing it is a bug in fingertrack, not in the user's data.
#define FT_ASSERT(cond, ...)                                                        \
  do {                                                                              \
    if (!(cond))                                                                    \
      ::fingertrack::core::detail::throw_internal(#cond, __FILE__, __LINE__,              \
                                            ::fingertrack::core::detail::concat(__VA_ARGS__)); \
  } while (0)

// User-input check: throws InputError(where, message) when cond is false.
#define FT_CHECK_INPUT(cond, where, ...)                                            \
  do {                                                                              \
    if (!(cond))                                                                    \
      throw ::fingertrack::core::InputError((where), ::fingertrack::core::detail::concat(__VA_ARGS__)); \
  } while (0)
