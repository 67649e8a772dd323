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
  int jobs = 1;  ///< runs verified at once, each in a copy of this command
  /// A --jobs worker: reports its runs (as JSON lines) and leaves the summary and the exit
  /// status to the parent, which sets every worker's runs together.
  bool worker = false;
};

/// Reruns each done run of the study and compares; 0 when every done run is reproduced, throws
/// RunError when one differs or fails now, or when none is done. `argv` is this process's, for
/// the --jobs workers (copies of the command, each given its share of the runs).
int verify_command(const VerifyArgs& args, char** argv);

}  // namespace caldera::cli
