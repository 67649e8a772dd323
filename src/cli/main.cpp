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
  if (!r.results_file.empty()) out["results_file"] = r.results_file;
  if (!r.curve.samples.empty()) {
    // Column-wise, as a plotting script wants it.
    nlohmann::ordered_json curve = nlohmann::ordered_json::object();
    const auto column = [&](const char* name, auto member) {
      nlohmann::json values = nlohmann::json::array();
      for (const auto& s : r.curve.samples) values.push_back(s.*member);
      curve[name] = values;
    };
    using S = caldera::stage::LoadSample;
    column("delta", &S::delta);
    column("fy", &S::fy);
    column("kinetic", &S::kinetic);
    column("work_trapdoor", &S::work_trapdoor);
    column("work_gravity", &S::work_gravity);
    column("time", &S::time);
    column("step", &S::step);
    out["load_curve"] = curve;
  }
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
  if (!r.results_file.empty()) std::printf("\nresults %s\n", r.results_file.c_str());
}

int run_command(const std::string& path, const std::vector<std::string>& overrides, const std::string& format,
                const std::string& output) {
  const caldera::Study study = caldera::load_study(path, overrides);
  caldera::cli::TerminalProgress progress(isatty(STDERR_FILENO) != 0);
  caldera::RunOptions options;
  options.progress = &progress;
  options.results_dir = output.empty() ? "runs/" + study.name : output;
  if (output == "none") options.results_dir.clear();
  const caldera::RunResult result = caldera::run_study(study, options);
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
  std::string output;
  run->add_option(
      "--output", output,
      "Directory for results.h5 and results.xdmf (default runs/<study name>; 'none' writes no files)");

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
    if (*run) return run_command(study_path, overrides, format, output);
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
