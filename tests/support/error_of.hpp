#pragma once
// Test helper: the message of the RunError a call throws, so that a test asserts on the words
// of an expected failure without a try block of its own.

#include <string>
#include <utility>

#include "core/error.hpp"

namespace caldera::testing {

/// The message of the RunError that `f()` throws, or "" where it returns.
template <class F>
std::string error_of(F&& f) {
  try {
    std::forward<F>(f)();
  } catch (const RunError& e) {
    return e.what();
  }
  return {};
}

}  // namespace caldera::testing
