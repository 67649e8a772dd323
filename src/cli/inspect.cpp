// The commands that read the catalogue and the runs' results: `query`, `status`, `show`,
// `table` and `measure` (`estimate` is cli/estimate.cpp).

#include "cli/inspect.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "catalog/paths.hpp"
#include "catalog/select.hpp"
#include "catalog/table.hpp"
#include "cli/cluster.hpp"
#include "cli/estimate.hpp"
#include "core/error.hpp"
#include "core/params.hpp"
#include "study/execute.hpp"
#include "study/identity.hpp"
#include "study/measure.hpp"
#include "study/slurm.hpp"
#include "study/study.hpp"

namespace caldera::cli {

std::string short_key(const std::string& key) { return key.substr(key.rfind('.') + 1); }

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (const char c : text + ",") {
    if (c == ',') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else if (c != ' ') {
      item += c;
    }
  }
  return out;
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

namespace {

/// A measured value for a table: empty where it is NaN (no kinematic band, say).
caldera::catalog::Value measured(double v) {
  if (std::isnan(v)) return {};
  return v;
}

/// The results file `run` names: the file itself, or the results file of the catalogued run
/// with that id (or prefix); a run that did not finish has none in the catalogue, but its run
/// directory keeps the one it wrote.
std::string results_path(caldera::catalog::Catalog& c, const std::string& catalog, const std::string& full) {
  const std::optional<caldera::catalog::RunRow> row = c.find(full);
  std::filesystem::path path = row->results_file;
  if (path.empty() && !row->run_dir.empty()) path = std::filesystem::path(row->run_dir) / "results.h5";
  if (path.empty()) return "";
  return caldera::catalog::recorded_path(catalog, path.string());
}

std::string results_path(const std::string& catalog, const std::string& run) {
  if (std::filesystem::is_regular_file(run)) return run;
  if (std::filesystem::is_directory(run)) {
    const std::filesystem::path inside = std::filesystem::path(run) / "results.h5";
    if (std::filesystem::is_regular_file(inside)) return inside.string();  // a run's folder
    throw caldera::InputError(
        run + ": is a folder without a results.h5; expected a results.h5, a run's folder or a run id");
  }
  // Not a run id: a results file's path that names no file.
  if (run.find('/') != std::string::npos || run.find('.') != std::string::npos) {
    throw caldera::InputError(run + ": no such results file (expected a results.h5 or a run id)");
  }
  caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog);
  const std::string full = resolve_run(c, catalog, run);
  const std::string path = results_path(c, catalog, full);
  if (path.empty()) throw caldera::InputError(catalog + ": run " + full + " wrote no results file");
  return path;
}

}  // namespace

/// The declared parameters for the catalogue's queries: every key, and the plain default of each
/// physics parameter that has one, as the catalogue stores a value. A run lacks a physics
/// parameter's row only when it was catalogued before the parameter existed, and such a
/// parameter's default is the behaviour from before it (it enters the ids only when set, and
/// its default never changes: ParamSpec::identity_when_set). A non-physics default (threads,
/// output.*) may have changed since, so a run without that row shows none.
caldera::catalog::Declared query_declarations() {
  caldera::catalog::Declared d;
  for (const caldera::ParamSpec& spec : caldera::declared_parameters()) {
    d.keys.push_back(spec.key);
    if (spec.physics && spec.fallback) d.defaults.emplace(spec.key, caldera::stored_default(spec));
  }
  return d;
}

int query_command(const std::string& catalog, const std::string& expr, const std::string& columns,
                  const std::string& format) {
  caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog);
  caldera::cli::sync_quietly(c);
  const auto table = caldera::catalog::select_runs(c.db(), expr, split_list(columns), query_declarations());
  std::cout << caldera::catalog::format_table(table, format);
  return 0;
}

int status_command(const std::string& catalog, const std::string& study) {
  caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog);
  caldera::cli::check_study_name(c, study, "status");
  caldera::cli::sync_quietly(c, study);
  caldera::cli::check_study_known(c, catalog, study, "status");
  // What Slurm says of the runs it was given, beside the catalogue.
  std::vector<std::string> jobs;
  {
    caldera::catalog::Statement j = c.db().prepare(
        "SELECT DISTINCT slurm_job FROM runs WHERE slurm_job IS NOT NULL AND (?1 = '' OR id IN "
        "(SELECT run_id FROM study_runs WHERE study = ?1))");
    j.bind(1, study);
    while (j.step()) jobs.push_back(j.text(0));
  }
  std::string slurm_error;
  const auto slurm_states = caldera::slurm::task_states(jobs, &slurm_error);
  if (!slurm_error.empty())
    std::cerr
        << "caldera: status: Slurm does not answer, so its column gives the tasks without their states: "
        << slurm_error << '\n';
  caldera::catalog::Statement q = c.db().prepare(
      "SELECT id, study, status, attempts, stage, delta, fraction, heartbeat_at, started_at, ended_at, host, "
      "pid, error, slurm_job, slurm_task, slurm_restarts FROM runs "
      "WHERE ?1 = '' OR id IN (SELECT run_id FROM study_runs WHERE study = ?1) "
      "ORDER BY study, created_at, id");
  q.bind(1, study);
  caldera::catalog::Table t;
  t.header = {"id", "study", "status", "attempts", "progress", "heartbeat", "host", "note"};
  if (!jobs.empty()) t.header.insert(t.header.begin() + 3, "slurm");
  std::map<std::string, int> counts;
  while (q.step()) {
    std::string status = q.text(2), progress, note = q.text(12), slurm;
    bool slurm_active = false;
    if (!q.is_null(13)) {
      const std::string task = q.text(13) + "_" + std::to_string(q.integer(14));
      const auto it = slurm_states.find(task);
      // Without Slurm's answer only the task is known, not its state.
      slurm = task + (!slurm_error.empty()       ? std::string()
                      : it == slurm_states.end() ? std::string(" (not known to Slurm now)")
                                                 : " " + it->second.state);
      if (it != slurm_states.end()) {
        slurm_active = caldera::slurm::active(it->second.state);
        const std::int64_t restarts = std::max(it->second.restarts, q.integer(15));
        if (restarts > 0) slurm += ", requeued " + std::to_string(restarts) + "x";
      }
    }
    if (status == "running" && !q.is_null(13) && !slurm_active && slurm_error.empty()) {
      // Its task ended without recording an end (killed, or its node lost).
      status = "running (stale)";
      note = "its Slurm task ended; the next caldera submit resumes it";
    } else if (status == "running" && q.is_null(13)) {
      // A run whose process is gone (this host) or whose heartbeat is old: the next
      // `caldera run` of its study takes it over.
      const bool here = q.text(10) == caldera::catalog::this_host();
      if ((here && !caldera::catalog::process_alive(q.integer(11))) ||
          caldera::catalog::age_seconds(q.text(7)) > 60) {
        status = "running (stale)";
        note = here ? "its process is gone; a new run of the study resumes it"
                    : "no heartbeat for a minute; a new run of the study resumes it";
      }
    }
    if (status == "running" || status == "running (stale)") {
      if (!q.is_null(6)) {
        char buf[160];
        // ETA from the share done so far of the current stage and the time since the start.
        const double f = q.real(6), elapsed = caldera::catalog::age_seconds(q.text(8));
        char eta[32] = "";
        if (status == "running" && f > 0.01 && f < 1.0 && elapsed < 1e9)
          std::snprintf(eta, sizeof eta, ", ETA %.0f s", elapsed * (1.0 - f) / f);
        std::snprintf(buf, sizeof buf, "%s, delta %.4g m, %.0f %%%s", q.text(4).c_str(), q.real(5), 100.0 * f,
                      eta);
        progress = buf;
      } else {
        progress = q.text(4);
      }
    }
    if (status == "interrupted" || status == "running (stale)" || status == "failed") {
      // What a resume would continue from.
      const auto kept = c.checkpoints_of(q.text(0));
      if (!kept.empty()) {
        if (!progress.empty()) progress += "; ";
        progress += "checkpoint at step " + std::to_string(kept.back().step);
      }
    }
    if (note.size() > 60) note = note.substr(0, 57) + "...";
    ++counts[status];
    std::vector<caldera::catalog::Value> row = {
        q.text(0),
        q.text(1),
        status,
        q.integer(3),
        progress,
        q.text(7),
        q.text(10) + (q.is_null(11) ? "" : ":" + std::to_string(q.integer(11))),
        note};
    if (!jobs.empty()) row.insert(row.begin() + 3, slurm);
    t.rows.push_back(std::move(row));
  }
  std::cout << caldera::catalog::format_table(t, "table");
  std::string summary;
  for (const auto& [status, n] : counts)
    summary += (summary.empty() ? "" : ", ") + std::to_string(n) + " " + status;
  std::cout << "\n"
            << t.rows.size() << (t.rows.size() == 1 ? " run" : " runs")
            << (summary.empty() ? "" : ": " + summary) << "\n";
  return 0;
}

/// The full id of the run `id` names (the id or an unambiguous prefix of it).
std::string resolve_run(caldera::catalog::Catalog& c, const std::string& catalog, const std::string& id) {
  // A run id is 16 hex digits; any leading part of one names the runs it begins.
  const bool hex = !id.empty() && id.size() <= 16 && std::all_of(id.begin(), id.end(), [](char ch) {
    return std::isxdigit(static_cast<unsigned char>(ch));
  });
  if (!hex) throw caldera::InputError("'" + id + "': expected a run id, or its first hex digits");
  std::string prefix = id;
  std::transform(prefix.begin(), prefix.end(), prefix.begin(),
                 [](unsigned char ch) { return std::tolower(ch); });
  caldera::catalog::Statement r = c.db().prepare("SELECT id FROM runs WHERE substr(id, 1, length(?1)) = ?1");
  r.bind(1, prefix);
  if (!r.step()) throw caldera::InputError(catalog + ": no run '" + id + "'");
  const std::string full = r.text(0);
  if (r.step()) throw caldera::InputError(catalog + ": '" + id + "' names several runs; give more of the id");
  return full;
}

int show_command(const std::string& catalog, const std::string& id) {
  caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog);
  const std::string full = resolve_run(c, catalog, id);
  caldera::catalog::Statement r = c.db().prepare("SELECT * FROM runs WHERE id = ?1");
  r.bind(1, full);
  r.step();
  std::printf("run %s\n\n", full.c_str());
  for (int k = 0; k < r.columns(); ++k) {
    if (r.is_null(k)) continue;
    std::printf("  %-14s %s\n", r.name(k).c_str(), caldera::catalog::display(r.value(k)).c_str());
  }
  // Every study that planned the run; `study` above is the first to catalogue it.
  std::string studies;
  for (const std::string& s : c.studies_of(full)) studies += (studies.empty() ? "" : ", ") + s;
  std::printf("  %-14s %s\n", "studies", studies.c_str());
  // A run that did not finish has no results file in the catalogue, but its directory may keep
  // what it wrote (its load curve and snapshots so far): plot_run.py draws it.
  const std::optional<caldera::catalog::RunRow> row = c.find(full);
  const std::string status = row ? row->status : "";
  if (status == "failed" || status == "interrupted" || status == "running") {
    const std::string partial = results_path(c, catalog, full);
    std::error_code ec;
    if (!partial.empty() && std::filesystem::exists(partial, ec)) {
      std::printf(
          "  %-14s %s (%s; not catalogued)\n", "results", partial.c_str(),
          status == "running" ? "what the run has written so far" : "what the run wrote before it stopped");
    }
  }
  std::printf("\nparameters\n");
  caldera::catalog::Statement p =
      c.db().prepare("SELECT key, value, kind FROM parameters WHERE run_id = ?1 ORDER BY key");
  p.bind(1, full);
  while (p.step()) {
    // A boolean as the study file writes it, as query's json gives it.
    const caldera::catalog::Value v = p.value(1);
    const auto* flag = std::get_if<std::int64_t>(&v);
    const std::string text = p.text(2) == "boolean" && flag != nullptr ? (*flag != 0 ? "true" : "false")
                                                                       : caldera::catalog::display(v);
    std::printf("  %-34s %s\n", p.text(0).c_str(), text.c_str());
  }
  std::printf("\nmetrics\n");
  for (const auto& m : c.metrics_of(full)) {
    std::printf("  %-34s %.10g %s\n", m.name.c_str(), m.value, m.unit.c_str());
  }
  caldera::catalog::Statement l = c.db().prepare(
      "SELECT count(*), min(delta), max(delta), min(fy), max(fy) FROM load_curve WHERE run_id = ?1");
  l.bind(1, full);
  l.step();
  std::printf("\nload curve: %lld samples", static_cast<long long>(l.integer(0)));
  if (l.integer(0) == 0 && status != "done") std::printf(" (a run's is catalogued once it is done)");
  if (l.integer(0) > 0) {
    std::printf(", delta %.6g to %.6g m, F_y %.6g to %.6g N/m", l.real(1), l.real(2), l.real(3), l.real(4));
  }
  std::printf("\n");
  print_run_estimates(c, full);
  return 0;
}

/// `caldera measure --runs EXPR`: each selected run measured again at its final state, or at the
/// snapshot nearest `at` (m; the earlier of two as near) unless it is NaN, one row a run. A run without
/// a results file (pending, or run with --output none) keeps its row, empty.
int measure_runs_command(const std::string& catalog, const std::string& expr,
                         const caldera::MeasureSettings& settings, double at, const std::string& format) {
  caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog);
  const auto selected = caldera::catalog::select_runs(c.db(), expr, {}, query_declarations());
  caldera::catalog::Table t;
  t.header = {"id",           "study",          "status",      "delta",           "theta", "n_extent_left",
              "theta_extent", "theta_velocity", "theta_count", "extent_fraction", "strain"};
  caldera::SnapshotChoice choice;
  choice.kind = std::isnan(at) ? caldera::SnapshotChoice::Kind::last : caldera::SnapshotChoice::Kind::nearest;
  choice.delta = at;
  for (const auto& row : selected.rows) {
    std::vector<caldera::catalog::Value> out = {row[0], row[1], row[2]};
    const std::string path = results_path(c, catalog, std::get<std::string>(row[0]));
    if (!path.empty() && std::filesystem::exists(path)) {
      const caldera::Measured m = caldera::measure_results(path, settings, choice);
      if (!m.snapshots.empty()) {
        const caldera::SnapshotBands& s = m.snapshots.front();
        out.insert(out.end(), {s.delta, s.bands.theta(), static_cast<std::int64_t>(s.bands.extent_left.count),
                               s.bands.theta_extent(), measured(s.bands.theta_velocity()),
                               static_cast<std::int64_t>(m.settings.count), m.settings.extent_fraction,
                               std::string(caldera::strain_measure_name(m.strain))});
      }
    }
    out.resize(t.header.size());
    t.rows.push_back(std::move(out));
  }
  std::cout << caldera::catalog::format_table(t, format);
  return 0;
}

/// `caldera measure RUN`: the run's shear bands measured again from its snapshots
/// (study/measure.hpp), one row per snapshot.
int measure_command(const std::string& catalog, const std::string& run,
                    const caldera::MeasureSettings& settings, const std::string& format) {
  const std::string path = results_path(catalog, run);
  const caldera::Measured m = caldera::measure_results(path, settings);
  caldera::catalog::Table t;
  t.header = {"snapshot",
              "delta",
              "door_speed",
              "theta_left",
              "theta_right",
              "theta",
              "n_extent_left",
              "n_extent_right",
              "theta_extent_left",
              "theta_extent_right",
              "theta_extent",
              "theta_velocity_left",
              "theta_velocity_right",
              "theta_velocity"};
  for (const caldera::SnapshotBands& s : m.snapshots) {
    const caldera::stage::ShearBands& b = s.bands;
    t.rows.push_back({std::int64_t{s.index}, s.delta, measured(s.door_speed), b.left.angle, b.right.angle,
                      b.theta(), static_cast<std::int64_t>(b.extent_left.count),
                      static_cast<std::int64_t>(b.extent_right.count), b.extent_left.angle,
                      b.extent_right.angle, b.theta_extent(), measured(b.velocity_left.angle),
                      measured(b.velocity_right.angle), measured(b.theta_velocity())});
  }
  // The settings the fits ran with: a line above a table for people, three columns of every
  // row where the output is for programs, so a saved csv or json file still says them.
  if (format == "table" || format == "markdown") {
    std::printf("%s: theta_count %zu, extent_fraction %s, strain %s\n\n", path.c_str(), m.settings.count,
                caldera::format_value(m.settings.extent_fraction).c_str(),
                caldera::strain_measure_name(m.strain));
  } else {
    t.header.insert(t.header.end(), {"theta_count", "extent_fraction", "strain"});
    for (auto& row : t.rows) {
      row.insert(row.end(), {static_cast<std::int64_t>(m.settings.count), m.settings.extent_fraction,
                             std::string(caldera::strain_measure_name(m.strain))});
    }
  }
  std::cout << caldera::catalog::format_table(t, format);
  return 0;
}

int table_command(const std::string& catalog, const std::string& spec_path, const std::string& format) {
  const caldera::catalog::TableSpec spec = caldera::catalog::load_table_spec(spec_path);
  caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog);
  caldera::cli::sync_quietly(c);
  std::cout << caldera::catalog::render_table(c.db(), spec, format, query_declarations());
  return 0;
}

}  // namespace caldera::cli
