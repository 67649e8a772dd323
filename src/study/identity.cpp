#include "study/identity.hpp"

#include <algorithm>

#include "core/sha256.hpp"

namespace caldera {

std::string canonical_physics(const ParamSet& params) {
  auto values = params.resolved();
  std::sort(values.begin(), values.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::string text;
  for (const auto& [key, value] : values) {
    const ParamSpec* spec = find_parameter(key);
    if (spec == nullptr || !spec->physics) continue;
    if (spec->identity_when_set && spec->fallback && *spec->fallback == value) continue;
    text += key + " = " + format_value(value) + "\n";
  }
  return text;
}

std::string run_id(const ParamSet& params) {
  return sha256_hex("caldera-run-v1\n" + canonical_physics(params)).substr(0, 16);
}

}  // namespace caldera
