#pragma once
// Test helper: a study built in code, the parameters given set and every other at its default.

#include <initializer_list>
#include <string>
#include <utility>

#include "core/params.hpp"
#include "study/study.hpp"

namespace caldera::testing {

inline Study make_study(const std::string& name,
                        std::initializer_list<std::pair<std::string, ParamValue>> values) {
  Study s;
  s.name = name;
  s.path = "(test)";
  const ParamOrigin o{"test", 0};
  for (const auto& [key, value] : values) s.params.set(key, value, o);
  return s;
}

}  // namespace caldera::testing
