// Error kinds shared by every part of vpsim, and always-on invariant checks.
//
// InputError: the user's input is wrong (file, key, value); the command exits 2.
// InternalError: a broken invariant inside vpsim; the command exits 1.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

#include "golden/input/quote.h"

namespace vpsim {

// Whatever a message holds, what() is one line with no control character:
// line breaks become spaces, every other control character and invalid
// UTF-8 byte an escape (golden/input/quote.h), so no input can drive the terminal
// or cut the message at a NUL. Quoted input is also bounded: quote_input.
struct InputError : std::runtime_error {
  explicit InputError(const std::string& msg) : std::runtime_error(escape_controls(msg, true)) {}
};

struct InternalError : std::logic_error {
  using std::logic_error::logic_error;
};

[[noreturn]] inline void fail_input(const std::string& msg) { throw InputError(msg); }

namespace detail {
[[noreturn]] inline void check_failed(const char* file, int line, const std::string& what) {
  std::ostringstream s;
  s << file << ":" << line << ": check failed: " << what;
  throw InternalError(s.str());
}
}  // namespace detail

}  // namespace vpsim

// Checks stay on in release builds: they guard invariants, not user input.
#define VPSIM_CHECK(cond)                                                     \
  do {                                                                        \
    if (!(cond)) ::vpsim::detail::check_failed(__FILE__, __LINE__, #cond);    \
  } while (0)

#define VPSIM_CHECK_OP(a, op, b)                                              \
  do {                                                                        \
    const auto& va_ = (a);                                                    \
    const auto& vb_ = (b);                                                    \
    if (!(va_ op vb_)) {                                                      \
      std::ostringstream os_;                                                 \
      os_ << #a " " #op " " #b " (" << va_ << " vs " << vb_ << ")";           \
      ::vpsim::detail::check_failed(__FILE__, __LINE__, os_.str());           \
    }                                                                         \
  } while (0)

#define VPSIM_CHECK_EQ(a, b) VPSIM_CHECK_OP(a, ==, b)
#define VPSIM_CHECK_LT(a, b) VPSIM_CHECK_OP(a, <, b)
#define VPSIM_CHECK_LE(a, b) VPSIM_CHECK_OP(a, <=, b)
#define VPSIM_CHECK_GE(a, b) VPSIM_CHECK_OP(a, >=, b)
