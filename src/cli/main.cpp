// The `caldera` command: parses arguments, calls one function per subcommand, and turns errors
// into messages and exit codes (0 done, 1 the run failed, 2 bad input).

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/progress.hpp"
#include "core/error.hpp"
#include "core/params.hpp"
#include "study/runner.hpp"
#include "study/study.hpp"

namespace {

using caldera::ParamValue;

nlohmann::json to_json(const ParamValue& v) {
  return std::visit([](const auto& x) { return nlohmann::json(x); }, v);
}

void print_json(const caldera::RunResult& r) {
  nlohmann::ordered_json out;
  out["study"] = r.study;
  out["file"] = r.path;
  out["status"] = "done";
  out["stages"] = r.stages;
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  for (const auto& [key, value] : r.parameters) params[key] = to_json(value);
  out["parameters"] = params;
  nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
  for (const auto& m : r.metrics.all()) metrics[m.name] = m.value;
  out["metrics"] = metrics;
  std::cout << out.dump(2) << '\n';
}

void print_text(const caldera::RunResult& r) {
  std::printf("study   %s (%s)\n", r.study.c_str(), r.path.c_str());
  std::string stages;
  for (const auto& s : r.stages) stages += (stages.empty() ? "" : ", ") + s;
  std::printf("stages  %s\n\n", stages.c_str());
  std::printf("%-28s %16s  %s\n", "metric", "value", "unit");
  for (const auto& m : r.metrics.all()) {
    std::printf("%-28s %16.8g  %s\n", m.name.c_str(), m.value, m.unit.c_str());
  }
}

int run_command(const std::string& path, const std::vector<std::string>& overrides,
                const std::string& format) {
  const caldera::Study study = caldera::load_study(path, overrides);
  caldera::cli::TerminalProgress progress(isatty(STDERR_FILENO) != 0);
  const caldera::RunResult result = caldera::run_study(study, &progress);
  progress.finish();
  if (format == "json") {
    print_json(result);
  } else {
    print_text(result);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"caldera: SPH studies of caldera collapse and the trapdoor problem"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("caldera ") + CALDERA_VERSION);

  CLI::App* params = app.add_subcommand("params", "List every parameter a study may set");

  CLI::App* run = app.add_subcommand("run", "Run a study's stages and print its metrics");
  std::string study_path;
  std::vector<std::string> overrides;
  std::string format = "text";
  run->add_option("study", study_path, "Study file (TOML)")->required();
  run->add_option("--set", overrides, "Override a parameter: key=value (repeatable)");
  run->add_option("--format", format, "Output: text or json")->check(CLI::IsMember({"text", "json"}));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  try {
    if (*params) {
      std::cout << caldera::format_parameter_listing();
      return 0;
    }
    if (*run) return run_command(study_path, overrides, format);
  } catch (const caldera::InputError& e) {
    std::cerr << "caldera: error: " << e.what() << '\n';
    return 2;
  } catch (const caldera::RunError& e) {
    std::cerr << "caldera: run failed: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "caldera: internal error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
