#include "study/execute.hpp"

#include <hdf5.h>
#include <sqlite3.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>

#include "build_info.inc"
#include "core/error.hpp"
#include "study/identity.hpp"

namespace caldera {

catalog::Provenance build_provenance() {
  catalog::Provenance p;
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  p.host = host;
  p.pid = static_cast<std::int64_t>(getpid());
  p.git_commit = CALDERA_GIT_COMMIT;
  p.git_dirty = CALDERA_GIT_DIRTY != 0;
  p.build_type = CALDERA_BUILD_TYPE;
  p.compiler = CALDERA_COMPILER;
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  p.libraries =
      "hdf5 " + std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release) +
      ", sqlite " + sqlite3_libversion() + ", toml++ " + std::to_string(TOML_LIB_MAJOR) + "." +
      std::to_string(TOML_LIB_MINOR) + "." + std::to_string(TOML_LIB_PATCH) + ", nlohmann-json " +
      std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." + std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
      std::to_string(NLOHMANN_JSON_VERSION_PATCH);
  p.code_version = CALDERA_VERSION;
  return p;
}

std::vector<catalog::ParameterRow> parameter_rows(const ParamSet& params) {
  std::vector<catalog::ParameterRow> rows;
  for (const auto& [key, value] : params.resolved()) {
    catalog::ParameterRow r{key, {}, ""};
    if (const auto* d = std::get_if<double>(&value)) {
      r.value = *d;
      r.kind = "real";
    } else if (const auto* i = std::get_if<std::int64_t>(&value)) {
      r.value = *i;
      r.kind = "integer";
    } else if (const auto* b = std::get_if<bool>(&value)) {
      r.value = std::int64_t{*b};
      r.kind = "boolean";
    } else if (const auto* s = std::get_if<std::string>(&value)) {
      r.value = *s;
      r.kind = "text";
    } else {
      r.value = format_value(value);
      r.kind = "list";
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

namespace {

/// Forwards progress and refreshes the run's heartbeat every few seconds.
class Heartbeat final : public stage::ProgressSink {
 public:
  Heartbeat(catalog::Catalog* catalog, std::string id, stage::ProgressSink* next)
      : catalog_(catalog), id_(std::move(id)), next_(next) {}
  void update(const stage::ProgressInfo& info) override {
    if (next_ != nullptr) next_->update(info);
    const auto now = std::chrono::steady_clock::now();
    if (catalog_ != nullptr && now - last_ > std::chrono::seconds(5)) {
      last_ = now;
      catalog_->heartbeat(id_, std::string(info.stage), info.delta, info.fraction);
    }
  }

 private:
  catalog::Catalog* catalog_;
  std::string id_;
  stage::ProgressSink* next_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

std::vector<catalog::MetricRow> metric_rows(const stage::Metrics& m) {
  std::vector<catalog::MetricRow> rows;
  for (const stage::Metric& x : m.all()) rows.push_back({x.name, x.value, x.unit});
  return rows;
}

std::vector<catalog::LoadRow> load_rows(const stage::LoadCurve& c) {
  std::vector<catalog::LoadRow> rows;
  for (const stage::LoadSample& s : c.samples) {
    rows.push_back({s.delta, s.fy, s.kinetic, s.work_trapdoor, s.work_gravity, s.time, s.step});
  }
  return rows;
}

}  // namespace

void execute_study(const std::vector<Study>& runs, const ExecuteOptions& options) {
  std::optional<catalog::Catalog> catalog;
  if (!options.catalog_path.empty()) catalog.emplace(options.catalog_path);
  catalog::Provenance who = build_provenance();
  std::vector<std::string> failures;
  for (const Study& run : runs) {
    who.threads = make_numerics(run.params).threads;
    RunReport report;
    report.run = &run;
    report.id = run_id(run.params);
    std::string dir;
    if (options.output == "none") {
      dir.clear();
    } else if (options.output.empty()) {
      dir = "runs/" + report.id;
    } else {
      dir = runs.size() == 1 ? options.output : options.output + "/" + report.id;
    }
    if (catalog && !options.execute) {
      const std::optional<catalog::RunRow> row = catalog->find(report.id);
      const std::string status = row ? row->status : "absent";
      report.outcome = status == "done" ? Outcome::catalogued : status == "failed" ? Outcome::failed : Outcome::not_run;
      if (row) report.error = status == "failed" ? row->error : status;
      if (status == "done") {
        report.metrics = catalog->metrics_of(report.id);
        report.results_file = row->results_file;
      }
      if (status == "failed") failures.push_back(report.id + " (" + report.error + ")");
      if (options.report) options.report(report);
      continue;
    }
    if (catalog) {
      catalog->add_run({report.id, run.name, run.path, dir, parameter_rows(run.params)});
      const catalog::Claim claim = catalog->claim(report.id, who, options.stale_seconds);
      if (claim != catalog::Claim::claimed) {
        report.outcome = claim == catalog::Claim::done ? Outcome::cache_hit : Outcome::running_elsewhere;
        if (claim == catalog::Claim::done) {
          report.metrics = catalog->metrics_of(report.id);
          report.results_file = catalog->find(report.id)->results_file;
        }
        if (options.report) options.report(report);
        continue;
      }
    }
    stage::ProgressSink* progress = options.progress ? options.progress(run, report.id) : nullptr;
    Heartbeat beat(catalog ? &*catalog : nullptr, report.id, progress);
    RunOptions ro;
    ro.progress = &beat;
    ro.results_dir = dir;
    try {
      report.result = run_study(run, ro);
    } catch (const std::exception& e) {
      if (catalog) catalog->stop(report.id, "failed", e.what());
      if (runs.size() == 1) throw;
      report.outcome = Outcome::failed;
      report.error = e.what();
      failures.push_back(report.id + " (" + report.error + ")");
      if (options.report) options.report(report);
      continue;
    }
    report.metrics = metric_rows(report.result.metrics);
    report.results_file = report.result.results_file;
    if (catalog)
      catalog->finish(report.id, report.results_file, report.metrics, load_rows(report.result.curve));
    if (options.report) options.report(report);
  }
  if (!failures.empty()) {
    std::string msg =
        std::to_string(failures.size()) + " of " + std::to_string(runs.size()) + " runs failed:";
    for (const std::string& f : failures) msg += "\n  " + f;
    throw RunError(msg);
  }
}

}  // namespace caldera
