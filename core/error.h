// Error types. Bad user input (a recipe key, a file, a dataset) throws InputError with a message
// that names the culprit; a broken internal contract throws Error via NGDF_CHECK. Only apps/
// turns exceptions into exit codes.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace ngdf {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Input that the user can fix: a recipe, a data file, a command-line argument.
class InputError : public Error {
 public:
  using Error::Error;
};

// Thrown when a cancellation was requested (Ctrl-C, a failed sibling task).
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

namespace detail {
[[noreturn]] void ThrowCheckFailure(const char* expr, const char* file, int line, const std::string& msg);
}  // namespace detail

}  // namespace ngdf

#define NGDF_CHECK(cond, msg)                                                                 \
  do {                                                                                        \
    if (!(cond)) {                                                                            \
      std::ostringstream ngdf_check_stream_;                                                  \
      ngdf_check_stream_ << msg;                                                              \
      ::ngdf::detail::ThrowCheckFailure(#cond, __FILE__, __LINE__, ngdf_check_stream_.str()); \
    }                                                                                         \
  } while (0)

// Throws InputError(msg) unless cond: for problems the user can fix.
#define NGDF_CHECK_INPUT(cond, msg)                       \
  do {                                                    \
    if (!(cond)) {                                        \
      std::ostringstream ngdf_check_stream_;              \
      ngdf_check_stream_ << msg;                          \
      throw ::ngdf::InputError(ngdf_check_stream_.str()); \
    }                                                     \
  } while (0)
