// Memory exhaustion is an input error, not a bug: an input (a volume's dims,
// an image's size, a view) asked for more memory than the host gives. Each
// allocation an input sizes turns std::bad_alloc into an InputError naming
// what it was for and the bytes it asked (docs/reliability.md "Memory").
#pragma once

#include <cstdint>
#include <new>
#include <string>

#include "golden/input/errors.h"

namespace vpsim {

[[noreturn]] inline void fail_out_of_memory(const std::string& what, uint64_t bytes) {
  fail_input("out of memory: " + what + " needs " + std::to_string(bytes) + " bytes (" +
             std::to_string((bytes + (uint64_t(1) << 20) - 1) >> 20) +
             " MiB), more than the host could allocate (lower the size, or raise the memory available)");
}

// f(), with std::bad_alloc reported as above.
template <class F>
decltype(auto) allocating(const std::string& what, uint64_t bytes, F&& f) {
  try {
    return f();
  } catch (const std::bad_alloc&) {
    fail_out_of_memory(what, bytes);
  }
}

}  // namespace vpsim
