#pragma once
// `caldera verify STUDY`: whether this build reproduces the study's catalogued runs, bit for bit
// (study/verify.hpp). Nothing is written to the catalogue.

#include <string>
#include <vector>

namespace caldera::cli {

struct VerifyArgs {
  std::string path;
  std::vector<std::string> overrides;
  std::string catalog = "caldera.db";
  std::string format = "text";
  std::string keep;  ///< a folder to keep the reruns in (DIR/<run id>); empty: a temporary one, removed
  std::vector<std::string> only;  ///< run ids or prefixes: verify only these of the study's runs
  bool progress = true;
};

/// Reruns each done run of the study and compares; 0 when every done run is reproduced, throws
/// RunError when one differs or fails now, or when none is done.
int verify_command(const VerifyArgs& args);

}  // namespace caldera::cli
