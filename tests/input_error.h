// The message of the InputError a call throws, for tests of bad inputs.
#pragma once

#include <gtest/gtest.h>

#include <exception>
#include <functional>
#include <string>

#include "golden/input/errors.h"

namespace vpsim::test {

// The message of the InputError `f` throws; fails the test if it throws
// anything else or nothing.
inline std::string input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no error";
  return "";
}

}  // namespace vpsim::test
