// The `caldera` command: parses arguments, calls one function per subcommand, and turns errors
// into messages and exit codes (0 done, 1 the run failed, 2 bad input).

#include <fcntl.h>
#include <omp.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "catalog/catalog.hpp"
#include "catalog/query.hpp"
#include "catalog/table.hpp"
#include "cli/cluster.hpp"
#include "cli/progress.hpp"
#include "core/error.hpp"
#include "core/params.hpp"
#include "study/estimate.hpp"
#include "study/execute.hpp"
#include "study/identity.hpp"
#include "study/measure.hpp"
#include "study/runner.hpp"
#include "study/signals.hpp"
#include "study/slurm.hpp"
#include "study/study.hpp"

namespace {

using caldera::ParamValue;

nlohmann::json to_json(const ParamValue& v) {
  return std::visit([](const auto& x) { return nlohmann::json(x); }, v);
}

/// `caldera params --format json`: every declared parameter for scripts, in listing order. `default`
/// is the value as a study writes it and `stored_default` as the catalogue stores it (a boolean
/// as 0 or 1, a list as its TOML), both null for a derived default, which `derived_default`
/// describes.
std::string parameter_listing_json() {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const caldera::ParamSpec& spec : caldera::declared_parameters()) {
    nlohmann::ordered_json p;
    p["key"] = spec.key;
    p["expected"] = caldera::describe_expected(spec);
    p["unit"] = spec.unit;
    p["default"] = spec.fallback ? to_json(*spec.fallback) : nlohmann::json();
    const caldera::catalog::Value stored = caldera::stored_default(spec);
    p["stored_default"] = std::visit(
        [](const auto& x) -> nlohmann::json {
          if constexpr (std::is_same_v<std::decay_t<decltype(x)>, std::monostate>) {
            return nullptr;
          } else {
            return x;
          }
        },
        stored);
    p["derived_default"] = spec.derived_default;
    p["physics"] = spec.physics;
    p["identity_when_set"] = spec.identity_when_set;
    p["description"] = spec.description;
    out.push_back(p);
  }
  return out.dump(2) + "\n";
}

/// A run's report as JSON, the same keys whether it ran now or came from the catalogue: id,
/// study, file, status, cache_hit, stages, parameters, metrics, results_file and the load
/// curve column by column, as a plotting script wants it.
/// A catalogued parameter as the JSON of its declared kind (a list is stored as its TOML text,
/// which is a JSON array too).
nlohmann::json to_json(const caldera::catalog::ParameterRow& p) {
  if (std::holds_alternative<std::monostate>(p.value)) return nullptr;
  if (p.kind == "boolean") return std::get<std::int64_t>(p.value) != 0;
  if (p.kind == "list") return nlohmann::json::parse(std::get<std::string>(p.value), nullptr, false);
  return std::visit(
      [](const auto& x) -> nlohmann::json {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, std::monostate>) {
          return nullptr;
        } else {
          return x;
        }
      },
      p.value);
}

nlohmann::ordered_json run_json(const std::string& id, const caldera::Study& run, bool cache_hit,
                                const std::vector<std::string>& stages, const nlohmann::ordered_json& params,
                                const std::vector<caldera::catalog::MetricRow>& metrics,
                                const std::string& results_file,
                                const std::vector<caldera::catalog::LoadRow>& curve) {
  nlohmann::ordered_json out;
  out["id"] = id;
  out["study"] = run.name;
  out["file"] = run.path;
  out["status"] = "done";
  out["cache_hit"] = cache_hit;
  out["stages"] = stages;
  out["parameters"] = params;
  nlohmann::ordered_json values = nlohmann::ordered_json::object();
  for (const auto& m : metrics) values[m.name] = m.value;
  out["metrics"] = values;
  if (!results_file.empty()) out["results_file"] = results_file;
  if (!curve.empty()) {
    nlohmann::ordered_json columns = nlohmann::ordered_json::object();
    const auto column = [&](const char* name, auto member) {
      nlohmann::json v = nlohmann::json::array();
      for (const auto& s : curve) v.push_back(s.*member);
      columns[name] = v;
    };
    using L = caldera::catalog::LoadRow;
    column("delta", &L::delta);
    column("fy", &L::fy);
    column("kinetic", &L::kinetic);
    column("work_trapdoor", &L::work_trapdoor);
    column("work_gravity", &L::work_gravity);
    column("time", &L::time);
    column("step", &L::step);
    out["load_curve"] = columns;
  }
  return out;
}

/// A run's metrics as a table of name, value and unit, the names' column as wide as the longest.
void print_metrics(const std::vector<caldera::catalog::MetricRow>& metrics) {
  int width = 28;
  for (const auto& m : metrics) width = std::max(width, static_cast<int>(m.name.size()));
  std::printf("%-*s %16s  %s\n", width, "metric", "value", "unit");
  for (const auto& m : metrics)
    std::printf("%-*s %16.8g  %s\n", width, m.name.c_str(), m.value, m.unit.c_str());
}

void print_text(const caldera::RunReport& r) {
  std::printf("study   %s (%s)\n", r.result.study.c_str(), r.result.path.c_str());
  std::printf("run     %s\n", r.id.c_str());
  std::string stages;
  for (const auto& s : r.result.stages) stages += (stages.empty() ? "" : ", ") + s;
  std::printf("stages  %s\n\n", stages.c_str());
  print_metrics(r.metrics);
  if (!r.results_file.empty()) std::printf("\nresults %s\n", r.results_file.c_str());
}

std::string describe_swept(const caldera::Study& run) {
  std::string s;
  for (const auto& [key, value] : run.swept)
    s += (s.empty() ? "" : ", ") + key + " = " + caldera::format_value(value);
  return s;
}

struct RunArgs {
  std::string path;
  std::vector<std::string> overrides;
  std::string format = "text";
  std::string output;
  std::string catalog = "caldera.db";
  bool dry_run = false;
  int jobs = 1;
  bool progress = true;
  bool fresh = false;       ///< discard checkpoints, start over
  bool resume_any = false;  ///< `caldera resume`: continue whatever the status
  std::string failed_since;  ///< a `--jobs` worker's: runs failed since then are not retried
};

/// Starts `jobs` copies of this command (without --jobs) and waits for them all; they share the
/// catalogue, so each claims different runs. Their reports go to /dev/null: the parent reports
/// from the catalogue afterwards. A run that one copy fails is not taken again by another
/// (--failed-since, the time the copies start). Returns false when a copy could not start;
/// `all_ok` becomes false when one exits with an error.
///
/// The copies share the cores: unless OMP_NUM_THREADS is set, each gets OMP_NUM_THREADS =
/// max(1, cores / jobs), which a run whose numerics.threads is 0 (every core) takes instead of
/// every core. Without it, two copies of all cores each took 2.9 times as long for a study on
/// two cores as one process did.
/// An explicit numerics.threads still wins; the thread count never changes a run's bits.
bool run_copies(int jobs, char** argv, bool& all_ok) {
  std::vector<std::string> words;
  for (char** a = argv; *a != nullptr; ++a) {
    const std::string w = *a;
    if (w == "--jobs" || w == "-j") {
      ++a;
      if (*a == nullptr) break;
      continue;
    }
    if (w.rfind("--jobs=", 0) == 0) continue;
    words.push_back(w);
  }
  words.push_back("--no-progress");
  words.push_back("--failed-since=" + caldera::catalog::utc_now());
  std::vector<char*> args;
  for (auto& w : words) args.push_back(w.data());
  args.push_back(nullptr);
  // The copies' environment: this one's, with the cores shared out (built before forking).
  std::vector<std::string> env_words;
  for (char** e = environ; *e != nullptr; ++e) env_words.emplace_back(*e);
  if (std::getenv("OMP_NUM_THREADS") == nullptr) {
    env_words.push_back("OMP_NUM_THREADS=" + std::to_string(std::max(1, omp_get_num_procs() / jobs)));
  }
  std::vector<char*> env;
  for (auto& w : env_words) env.push_back(w.data());
  env.push_back(nullptr);
  std::vector<pid_t> children;
  for (int k = 0; k < jobs; ++k) {
    const pid_t pid = fork();
    if (pid == 0) {
      const int null = open("/dev/null", O_WRONLY);
      if (null >= 0) dup2(null, STDOUT_FILENO);
      execve("/proc/self/exe", args.data(), env.data());
      _exit(127);
    }
    if (pid < 0) return false;
    children.push_back(pid);
  }
  // Wait for them, looking for a stop signal every tenth of a second: a blocking waitpid would
  // not see one, since the stop handlers restart it (std::signal's BSD semantics). A stop
  // signal goes to every worker still running (a scheduler or `kill PID` may have signalled only
  // this process), once; they checkpoint and exit, and this waits for them.
  bool forwarded = false;
  std::size_t running = children.size();
  while (running > 0) {
    if (const int sig = caldera::pending_stop_signal(); sig != 0 && !forwarded) {
      for (const pid_t child : children)
        if (child > 0) kill(child, sig);
      forwarded = true;
    }
    for (pid_t& child : children) {
      if (child <= 0) continue;
      int status = 0;
      const pid_t r = waitpid(child, &status, WNOHANG);
      if (r == child || (r < 0 && errno != EINTR)) {  // it exited (or is not ours to wait for)
        // A failure that the catalogue holds, the report tells; one it does not (a refusal, a
        // catalogue error) the worker said, and the exit status says there was one.
        if (r == child && WIFEXITED(status) && WEXITSTATUS(status) != 0) all_ok = false;
        if (r == child && WIFSIGNALED(status) && !forwarded) all_ok = false;  // killed, not stopped
        child = 0;
        --running;
      }
    }
    if (running == 0) break;
    const timespec tenth{0, 100'000'000};
    nanosleep(&tenth, nullptr);  // a signal ends it early
  }
  return true;
}

/// A catalogued run's metrics as text lines or a JSON object.
void print_cached_text(const caldera::RunReport& r) {
  std::printf("study   %s (%s)\n", r.run->name.c_str(), r.run->path.c_str());
  std::printf("run     %s: %s; its catalogued metrics:\n\n", r.id.c_str(),
              r.outcome == caldera::Outcome::cache_hit ? "cache hit, done before" : "done");
  print_metrics(r.metrics);
  if (!r.results_file.empty()) std::printf("\nresults %s\n", r.results_file.c_str());
}

/// Whether `t` is a time as utc_now writes it, 2026-12-14T02:00:00.000Z, the only form whose
/// text order is the time order.
bool is_utc_time(const std::string& t) {
  const std::string form = "dddd-dd-ddTdd:dd:dd.dddZ";
  if (t.size() != form.size()) return false;
  for (std::size_t k = 0; k < form.size(); ++k) {
    if (form[k] == 'd' ? !std::isdigit(static_cast<unsigned char>(t[k])) : t[k] != form[k]) return false;
  }
  return true;
}

int run_command(const RunArgs& args, char** argv) {
  caldera::install_stop_handlers();
  if (!args.failed_since.empty() && !is_utc_time(args.failed_since)) {
    throw caldera::InputError("--failed-since " + args.failed_since +
                              ": expected a UTC time such as 2026-12-14T02:00:00.000Z");
  }
  const std::vector<caldera::Study> runs = caldera::expand_study(args.path, args.overrides);
  if (args.catalog != "none") caldera::catalog::check_catalogue_path(args.catalog);
  // --output names a folder (a run's, or a sweep's parent of them): a file there cannot be one.
  if (args.output != "none" && !args.output.empty() && std::filesystem::exists(args.output) &&
      !std::filesystem::is_directory(args.output)) {
    throw caldera::InputError("--output " + args.output + ": is a file; expected a folder for the results");
  }
  bool workers_ok = true;
  if (args.jobs > 1 && !args.dry_run) {
    if (args.catalog == "none")
      throw caldera::InputError("--jobs: expected a catalogue to share (not --catalog none)");
    if (!run_copies(args.jobs, argv, workers_ok))
      throw caldera::RunError("--jobs: cannot start the worker processes");
    if (const int sig = caldera::pending_stop_signal(); sig != 0) {
      throw caldera::Interrupted(sig, std::string("interrupted by ") + caldera::signal_name(sig) +
                                          "; the worker processes checkpointed their runs");
    }
  }
  if (args.dry_run) {
    // What a run would do, from the catalogue if there is one (read only: no migration, and
    // nothing written, whoever's file it is).
    std::vector<std::string> ids, plans, statuses;
    std::optional<caldera::catalog::Database> db;
    // An empty file, or one no caldera has set up (schema version 0), holds no runs.
    if (args.catalog != "none" && std::filesystem::exists(args.catalog) &&
        std::filesystem::file_size(args.catalog) > 0) {
      db.emplace(args.catalog, nullptr, caldera::catalog::Access::read_only);
      caldera::catalog::Statement v = db->prepare("PRAGMA user_version");
      if (!v.step() || v.integer(0) == 0) db.reset();
    }
    std::size_t to_run = 0;
    for (const caldera::Study& run : runs) {
      ids.push_back(caldera::run_id(run.params));
      std::string status = "new";
      std::int64_t attempts = 0;
      if (db) {
        caldera::catalog::Statement q =
            db->prepare("SELECT status, attempts, slurm_job FROM runs WHERE id = ?1");
        q.bind(1, ids.back());
        if (q.step()) {
          status = q.text(0);
          // A run given to Slurm has its attempts in its directory's record, which a dry run
          // does not take in: counted as attempted, so not judged refused.
          attempts = q.is_null(2) ? q.integer(1) : 1;
        }
      }
      // A run never attempted here is refused over what another attempt left in its folder.
      const std::string problem =
          !args.fresh && status != "done" && attempts == 0
              ? caldera::directory_problem(caldera::run_directory(args.output, runs.size(), ids.back()),
                                           ids.back())
              : "";
      if (!problem.empty()) status = "refused";
      statuses.push_back(status);
      plans.push_back(status == "done"      ? "done: a cache hit"
                      : status == "new"     ? "would run"
                      : status == "refused" ? "would be refused without --fresh: " + problem
                                            : status + ": would run");
      if (status != "done" && status != "refused") ++to_run;
    }
    if (args.format == "json") {
      nlohmann::ordered_json out = nlohmann::ordered_json::array();
      for (std::size_t k = 0; k < runs.size(); ++k) {
        nlohmann::ordered_json r;
        r["id"] = ids[k];
        nlohmann::ordered_json swept = nlohmann::ordered_json::object();
        for (const auto& [key, value] : runs[k].swept) swept[key] = to_json(value);
        r["swept"] = swept;
        r["status"] = statuses[k];
        r["would_run"] = statuses[k] != "done" && statuses[k] != "refused";
        out.push_back(r);
      }
      std::cout << out.dump(2) << '\n';
      return 0;
    }
    std::printf("%zu run%s of %s, %zu to execute\n", runs.size(), runs.size() == 1 ? "" : "s",
                args.path.c_str(), to_run);
    for (std::size_t k = 0; k < runs.size(); ++k) {
      std::printf("%s  %s  (%s)\n", ids[k].c_str(), describe_swept(runs[k]).c_str(), plans[k].c_str());
    }
    return 0;
  }
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  std::optional<caldera::cli::TerminalProgress> progress;
  caldera::ExecuteOptions options;
  options.catalog_path = args.catalog == "none" ? "" : args.catalog;
  options.output = args.output;
  options.execute = args.jobs <= 1;  // with --jobs the copies executed; report what they did
  options.fresh = args.fresh;
  options.resume_any = args.resume_any;
  options.failed_since = args.failed_since;
  options.notice = [&](const std::string& text) {
    if (progress) progress->finish();
    std::cerr << "caldera: " << text << '\n';
  };
  options.progress = [&](const caldera::Study&, const std::string&) {
    progress.emplace(args.progress && isatty(STDERR_FILENO) != 0);
    return &*progress;
  };
  bool first = true;
  options.report = [&](const caldera::RunReport& r) {
    if (progress) progress->finish();
    progress.reset();
    if (args.format == "json") {
      nlohmann::ordered_json params = nlohmann::ordered_json::object();
      if (r.outcome == caldera::Outcome::executed) {
        for (const auto& [key, value] : r.result.parameters) params[key] = to_json(value);
        all.push_back(run_json(r.id, *r.run, false, r.result.stages, params, r.metrics, r.result.results_file,
                               r.curve));
      }
      if (r.outcome == caldera::Outcome::cache_hit || r.outcome == caldera::Outcome::catalogued) {
        // The parameters the run was made with, as the catalogue holds them (this invocation's
        // may differ in what is not physics, such as numerics.threads).
        for (const caldera::catalog::ParameterRow& p : r.parameters) params[p.key] = to_json(p);
        std::vector<std::string> stages;
        for (const auto& stage : caldera::make_stages(r.run->params)) stages.emplace_back(stage->name());
        all.push_back(run_json(r.id, *r.run, r.outcome == caldera::Outcome::cache_hit, stages, params,
                               r.metrics, r.results_file, r.curve));
      }
      return;
    }
    if (!first) std::printf("\n");
    first = false;
    if (!r.run->swept.empty()) std::printf("sweep   %s\n", describe_swept(*r.run).c_str());
    switch (r.outcome) {
      case caldera::Outcome::executed:
        print_text(r);
        break;
      case caldera::Outcome::cache_hit:
      case caldera::Outcome::catalogued:
        print_cached_text(r);
        break;
      case caldera::Outcome::running_elsewhere:
        std::printf("run     %s: running in another process; skipped\n", r.id.c_str());
        break;
      case caldera::Outcome::failed:
        std::printf("run     %s: failed: %s\n", r.id.c_str(), r.error.c_str());
        break;
      case caldera::Outcome::not_run:
        std::printf("run     %s: not run (%s)\n", r.id.c_str(), r.error.c_str());
        break;
    }
  };
  try {
    caldera::execute_study(runs, options);
  } catch (const caldera::RunsFailed&) {
    // A --jobs worker's failures are in the catalogue, or it said them itself, and the --jobs
    // process reports every run's from there, once.
    if (args.failed_since.empty()) throw;
    return 1;
  }
  if (!workers_ok) {
    throw caldera::RunError("--jobs: a worker process ended with an error (its message is above)");
  }
  // One run prints one object; a sweep prints the array of its runs.
  if (args.format == "json") {
    std::cout << (runs.size() == 1 && all.size() == 1 ? all.front() : all).dump(2) << '\n';
  }
  return 0;
}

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
  if (!slurm_error.empty()) std::cerr << "caldera: status: Slurm does not answer, so its column is empty: " << slurm_error << '\n';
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
      slurm = task + " " + (it == slurm_states.end() ? std::string("(not known to Slurm now)") : it->second.state);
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
    std::vector<caldera::catalog::Value> row = {q.text(0), q.text(1), status, q.integer(3), progress, q.text(7),
                      q.text(10) + (q.is_null(11) ? "" : ":" + std::to_string(q.integer(11))), note};
    if (!jobs.empty()) row.insert(row.begin() + 3, slurm);
    t.rows.push_back(std::move(row));
  }
  std::cout << caldera::catalog::format_table(t, "table");
  std::string summary;
  for (const auto& [status, n] : counts)
    summary += (summary.empty() ? "" : ", ") + std::to_string(n) + " " + status;
  std::cout << "\n" << t.rows.size() << " runs" << (summary.empty() ? "" : ": " + summary) << "\n";
  if (t.rows.empty() && !study.empty()) {  // a misspelt name, most likely: say which there are
    std::string names;
    caldera::catalog::Statement n = c.db().prepare("SELECT DISTINCT study FROM study_runs ORDER BY study");
    while (n.step()) names += (names.empty() ? "" : ", ") + n.text(0);
    std::cout << "no study '" << study << "' in " << catalog
              << (names.empty() ? " (it has none yet)" : "; its studies: " + names) << "\n";
  }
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

/// `caldera resume RUN`: the run's own study file (run.toml in its directory), resumed from its
/// newest usable checkpoint.
int resume_command(RunArgs args, const std::string& id, char** argv) {
  std::string dir, full;
  {
    caldera::catalog::Catalog c = caldera::catalog::Catalog::open_existing(args.catalog);
    full = resolve_run(c, args.catalog, id);
    const std::optional<caldera::catalog::RunRow> row = c.find(full);
    if (row->status == "done") throw caldera::InputError(args.catalog + ": run " + full + " is done; nothing to resume");
    dir = row->run_dir;
    if (dir.empty()) throw caldera::InputError(args.catalog + ": run " + full + " writes no files, so it has no checkpoints");
  }
  args.path = (std::filesystem::path(dir) / "run.toml").string();
  if (!std::filesystem::exists(args.path))
    throw caldera::InputError(args.path + ": missing: the run directory holds no study file to resume from");
  // The study file must still be the run's: an edited one would start another run.
  const std::string now = caldera::run_id(caldera::load_study(args.path, args.overrides).params);
  if (now != full) {
    throw caldera::InputError(args.path + ": its parameters are now those of run " + now + ", not of run " +
                              full +
                              " (the file was changed after the run began); restore it, or run the changed "
                              "study as a new run");
  }
  args.output = dir;
  args.resume_any = true;
  return run_command(args, argv);
}

/// Four significant digits: what an error estimate deserves.
std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string results_path(caldera::catalog::Catalog& c, const std::string& catalog, const std::string& full);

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
      c.db().prepare("SELECT key, value FROM parameters WHERE run_id = ?1 ORDER BY key");
  p.bind(1, full);
  while (p.step())
    std::printf("  %-34s %s\n", p.text(0).c_str(), caldera::catalog::display(p.value(1)).c_str());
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
  if (const std::optional<caldera::DxEstimate> e = caldera::estimate_dx(c, full)) {
    std::printf("\ndx error estimate (study/estimate.hpp): series in scene.dx");
    for (const caldera::SeriesRun& s : e->series) std::printf(" %.6g", s.dx);
    std::printf(" m, the finest's partner %.6g m\n", e->series[e->partner].dx);
    std::printf("  %-34s %-12s %-12s %s\n", "measure", "estimate", "vs finest", "finest's error");
    const auto line = [](const std::string& what, const caldera::MeasureEstimate& m) {
      std::printf("  %-34s %-12s %-12s %s\n", what.c_str(), format_number(m.error()).c_str(),
                  format_number(m.vs_finest).c_str(), format_number(m.finest_error).c_str());
    };
    line("F/F0 curve (RMS over delta)", e->load);
    for (const caldera::DxEstimate::Metric& m : e->metrics)
      line(m.name + (m.unit.empty() ? "" : " (" + m.unit + ")"), m.estimate);
  }
  return 0;
}

/// `caldera estimate [EXPR]`: each selected done run's dx error estimate (study/estimate.hpp),
/// for the F/F0 curve and the metrics named in `metrics`. A name given (`named`) that no
/// catalogued run has as a metric is refused: its column would be empty for a misspelling. The
/// default names are not checked, so that a catalogue without a theta yet gives empty columns.
int estimate_command(const std::string& catalog, const std::string& expr, const std::string& metrics,
                     bool named, const std::string& format) {
  caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog);
  caldera::cli::sync_quietly(c);
  const std::vector<std::string> names = split_list(metrics);
  if (const std::vector<std::string> unknown =
          named ? caldera::unknown_metrics(c, names) : std::vector<std::string>{};
      !unknown.empty()) {
    std::string list;
    for (const std::string& n : unknown) list += (list.empty() ? "'" : ", '") + n + "'";
    throw caldera::InputError(
        catalog + ": estimate --metrics: no run has a metric " + list +
        "; expected metric names as `caldera show RUN` lists them (theta, theta_extent, "
        "theta_velocity, snapshot_1.theta, Fy_final_ratio, ...)");
  }
  const auto selected = caldera::catalog::select_runs(c.db(), expr, {"scene.dx"}, query_declarations());
  const caldera::SeriesIndex index(c, "scene.dx");
  caldera::catalog::Table t;
  t.header = {"id", "study", "dx", "series_dx", "partner_dx", "F_error", "F_vs_finest"};
  for (const std::string& n : names) t.header.push_back(n + "_error");
  const auto number = [](double v) -> caldera::catalog::Value {
    if (std::isnan(v)) return {};
    return std::stod(format_number(v));
  };
  for (const auto& row : selected.rows) {
    const std::string id = std::get<std::string>(row[0]);
    if (std::get<std::string>(row[2]) != "done") continue;
    std::vector<caldera::catalog::Value> out = {id, row[1], row[3]};
    const std::optional<caldera::DxEstimate> e = caldera::estimate_dx(c, index, id, names);
    if (!e) {
      out.emplace_back(std::string("none"));
      out.resize(t.header.size());
      t.rows.push_back(std::move(out));
      continue;
    }
    std::string dxs;
    for (const caldera::SeriesRun& s : e->series) dxs += (dxs.empty() ? "" : " ") + format_number(s.dx);
    out.insert(out.end(), {dxs, e->series[e->partner].dx, number(e->load.error()), number(e->load.vs_finest)});
    for (const std::string& n : names) {
      caldera::catalog::Value v;
      for (const caldera::DxEstimate::Metric& m : e->metrics)
        if (m.name == n) v = number(m.estimate.error());
      out.push_back(v);
    }
    t.rows.push_back(std::move(out));
  }
  std::cout << caldera::catalog::format_table(t, format);
  return 0;
}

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
  if (path.is_relative()) {
    const std::filesystem::path beside = std::filesystem::absolute(catalog).parent_path() / path;
    if (std::filesystem::exists(beside)) path = beside;
  }
  return path.string();
}

std::string results_path(const std::string& catalog, const std::string& run) {
  if (std::filesystem::is_regular_file(run)) return run;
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"caldera: SPH studies of caldera collapse and the trapdoor problem"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("caldera ") + CALDERA_VERSION);

  CLI::App* params = app.add_subcommand("params", "List every parameter a study may set");
  std::string params_format = "text";
  params->add_option("--format", params_format, "text, or json for scripts")
      ->check(CLI::IsMember({"text", "json"}));

  std::string catalog_path = "caldera.db";
  CLI::App* query = app.add_subcommand("query", "List the catalogued runs an expression selects");
  std::string query_expr, query_columns, query_format = "table";
  query->add_option("expr", query_expr, "e.g. 'psi0 = 30 and H = 0.2' (empty: every run)");
  query->add_option("--columns", query_columns,
                    "Columns to show besides id, study, status (comma-separated)");
  query->add_option("--format", query_format, "table, csv, json or markdown")
      ->check(CLI::IsMember({"table", "csv", "json", "markdown"}));
  query->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db)");

  CLI::App* status = app.add_subcommand("status", "Each catalogued run's status and progress");
  std::string status_study;
  status->add_option("study", status_study, "Only this study (its study.name)");
  status->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db)");

  CLI::App* table = app.add_subcommand("table", "Regenerate a comparison table from the catalogue");
  std::string table_spec, table_format = "markdown";
  table->add_option("spec", table_spec, "Table spec (TOML), e.g. analysis/tables/theta_psi.toml")->required();
  table->add_option("--format", table_format, "markdown, csv or latex")
      ->check(CLI::IsMember({"markdown", "csv", "latex"}));
  table->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db)");

  CLI::App* show = app.add_subcommand("show", "Everything the catalogue holds about one run");
  std::string show_id;
  show->add_option("run", show_id, "The run's id (or an unambiguous prefix)")->required();
  show->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db)");

  CLI::App* measure = app.add_subcommand(
      "measure", "A run's shear bands measured again from its results file, with other fit settings");
  std::string measure_run, measure_format = "table";
  std::int64_t measure_count = 0;
  double measure_fraction = 0.0;
  std::string measure_expr;
  CLI::Option* measure_run_opt = measure->add_option(
      "run", measure_run, "A results file (results.h5), or a catalogued run's id or prefix");
  CLI::Option* measure_runs_opt = measure->add_option(
      "--runs", measure_expr, "Instead of one run: every catalogued run this query selects, at its end");
  double measure_at = 0.0;
  CLI::Option* measure_at_opt = measure->add_option(
      "--delta", measure_at, "With --runs: the snapshot nearest this displacement (m) instead of the end");
  // The ranges a study's analysis.* keys take (core/declarations.cpp), for the options that stand in for
  // them.
  const auto within = [](double lo, double hi, bool open_lo, bool open_hi, const std::string& what) {
    return CLI::Validator(
        [=](std::string& text) -> std::string {
          double x = 0.0;
          const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
          const bool ok = ec == std::errc() && end == text.data() + text.size() && std::isfinite(x) &&
                          (open_lo ? x > lo : x >= lo) && (open_hi ? x < hi : x <= hi);
          return ok ? std::string() : "expected " + what + ", got '" + text + "'";
        },
        what);
  };
  measure_at_opt->check(within(0.0, 1e300, false, false, "a displacement (m) of 0 or more"));
  measure_at_opt->needs(measure_runs_opt);
  measure_run_opt->excludes(measure_runs_opt);
  measure->callback([&] {
    if (!*measure_run_opt && !*measure_runs_opt)
      throw CLI::ValidationError("measure: expected a RUN (a run id or a results file) or --runs EXPR");
  });
  CLI::Option* measure_count_opt =
      measure
          ->add_option("--theta-count", measure_count,
                       "Particles a side for the top fit (default: the run's analysis.theta_count)")
          ->check(CLI::Range(std::int64_t{2}, std::int64_t{100000}));
  CLI::Option* measure_fraction_opt =
      measure
          ->add_option("--extent-fraction", measure_fraction,
                       "Share of a side's largest strain for the extent fit (default: the run's "
                       "analysis.extent_fraction)")
          ->check(within(0.0, 1.0, true, true, "a share between 0 and 1, both excluded"));
  std::string measure_strain = "equivalent";
  measure
      ->add_option(
          "--strain", measure_strain,
          "The strain both fits rank particles by: equivalent (eps_s, the run's own) or xy (|eps_xy|)")
      ->check(CLI::IsMember(std::vector<std::string>(caldera::kStrainMeasureNames.begin(),
                                                     caldera::kStrainMeasureNames.end())));
  measure->add_option("--format", measure_format, "table, csv, json or markdown")
      ->check(CLI::IsMember({"table", "csv", "json", "markdown"}));
  measure->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db), for a run id");

  CLI::App* estimate = app.add_subcommand(
      "estimate", "Each done run's dx error estimate, from the runs the same but for scene.dx");
  std::string estimate_expr, estimate_format = "table", estimate_metrics = "theta,theta_extent";
  estimate->add_option("expr", estimate_expr, "Which runs, as for query (empty: every done run)");
  CLI::Option* estimate_metrics_opt = estimate->add_option(
      "--metrics,--thetas", estimate_metrics,
      "The metrics to estimate besides the F/F0 curve (comma-separated; default theta,theta_extent; "
      "e.g. snapshot_1.theta, theta_velocity, Fy_final_ratio), each in its own unit");
  estimate->add_option("--format", estimate_format, "table, csv, json or markdown")
      ->check(CLI::IsMember({"table", "csv", "json", "markdown"}));
  estimate->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db)");

  CLI::App* run = app.add_subcommand("run", "Run a study's stages and print its metrics");
  RunArgs args;
  run->add_option("study", args.path, "Study file (TOML)")->required();
  run->add_option("--set", args.overrides, "Override a parameter: key=value (repeatable)");
  run->add_option("--format", args.format, "Output: text or json")->check(CLI::IsMember({"text", "json"}));
  run->add_option(
      "--output", args.output,
      "Directory for results.h5 and results.xdmf (default runs/<run id>; for a sweep, DIR/<run id>; "
      "'none' writes no files)");
  run->add_option("--catalog", args.catalog,
                  "The run catalogue (SQLite; default ./caldera.db; 'none' keeps none)");
  run->add_flag("--dry-run", args.dry_run,
                "List the runs the study expands into (id and swept values); run nothing");
  run->add_option("--jobs,-j", args.jobs,
                  "Run this many processes at once, sharing the catalogue and the cores (each gets cores / N "
                  "threads unless OMP_NUM_THREADS or numerics.threads says otherwise)")
      ->check(CLI::Range(1, 4096));
  bool no_progress = false;
  run->add_flag("--no-progress", no_progress, "Never show the progress line");
  run->add_flag("--fresh", args.fresh,
                "Discard the runs' checkpoints and start them from their first stage (instead of resuming "
                "interrupted ones)");
  run->add_option("--failed-since", args.failed_since,
                  "(for the worker processes of --jobs) leave runs that failed at or after this UTC time "
                  "failed instead of resuming them")
      ->group("");

  CLI::App* resume = app.add_subcommand("resume", "Resume one interrupted run from its newest usable checkpoint");
  std::string resume_id;
  resume->add_option("run", resume_id, "The run's id (or an unambiguous prefix)")->required();
  resume->add_option("--format", args.format, "Output: text or json")->check(CLI::IsMember({"text", "json"}));
  resume->add_option("--catalog", args.catalog, "The run catalogue (default ./caldera.db)");
  resume->add_flag("--no-progress", no_progress, "Never show the progress line");

  CLI::App* submit = app.add_subcommand("submit", "Submit a study's runs that are not done as a Slurm job array");
  caldera::cli::SubmitArgs submit_args;
  submit->add_option("study", submit_args.path, "Study file (TOML)")->required();
  submit->add_option("--set", submit_args.overrides, "Override a parameter: key=value (repeatable)");
  submit->add_option("--catalog", submit_args.catalog, "The run catalogue (default ./caldera.db)");
  submit->add_option("--output", submit_args.output, "Where the run directories go (default ./runs; each run in DIR/<run id>)");
  submit->add_option("--slurm-option", submit_args.slurm_options,
                     "An sbatch option for every task, e.g. --slurm-option=--partition=long (repeatable)");
  submit->add_option("--prologue", submit_args.prologue,
                     "A shell line each task runs before caldera, e.g. --prologue 'module load hdf5' (repeatable)");
  submit->add_option("--runs-per-task", submit_args.runs_per_task, "Runs one array task executes in turn (default 1)")
      ->check(CLI::Range(1, 100000));
  submit->add_option("--time", submit_args.time, "Time limit of each task, as sbatch --time takes it (default 60 minutes)");
  submit->add_option("--cpus", submit_args.cpus, "CPUs (threads) per task (default 1)")->check(CLI::Range(1, 4096));
  submit->add_option("--mem", submit_args.memory, "Memory per task, as sbatch --mem takes it (default: the partition's)");
  submit->add_option("--signal-lead", submit_args.signal_lead,
                     "Seconds before the time limit at which a task is sent SIGTERM to checkpoint and requeue (default 120)")
      ->check(CLI::Range(10, 86400));
  submit->add_flag("--dry-run", submit_args.dry_run, "Print the batch script and the task list; submit nothing");
  submit->add_flag("--fresh", submit_args.fresh,
                   "Discard the runs' checkpoints, records and results first, so that they start over");

  CLI::App* task = app.add_subcommand("task", "Run runs recorded in their own directories (what a Slurm array task runs)");
  std::vector<std::string> task_dirs;
  task->add_option("run_dirs", task_dirs, "Run directories, each holding the run.toml caldera submit wrote")->required();

  CLI::App* sync = app.add_subcommand("sync", "Take into the catalogue what runs recorded in their own directories");
  std::string sync_study;
  sync->add_option("study", sync_study, "Only this study (its study.name)");
  sync->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db)");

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
    if (*query) return query_command(catalog_path, query_expr, query_columns, query_format);
    if (*status) return status_command(catalog_path, status_study);
    if (*submit) return caldera::cli::submit_command(submit_args);
    if (*task) return caldera::cli::task_command(task_dirs);
    if (*sync) return caldera::cli::sync_command(catalog_path, sync_study);
    if (*show) return show_command(catalog_path, show_id);
    if (*measure) {
      caldera::MeasureSettings settings;
      if (*measure_count_opt) settings.theta_count = measure_count;
      if (*measure_fraction_opt) settings.extent_fraction = measure_fraction;
      settings.strain = caldera::strain_measure(measure_strain);
      if (*measure_runs_opt) {
        const double at = *measure_at_opt ? measure_at : std::numeric_limits<double>::quiet_NaN();
        return measure_runs_command(catalog_path, measure_expr, settings, at, measure_format);
      }
      return measure_command(catalog_path, measure_run, settings, measure_format);
    }
    if (*estimate)
      return estimate_command(catalog_path, estimate_expr, estimate_metrics,
                              estimate_metrics_opt->count() > 0, estimate_format);
    if (*table) {
      const caldera::catalog::TableSpec spec = caldera::catalog::load_table_spec(table_spec);
      caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog_path);
      caldera::cli::sync_quietly(c);
      std::cout << caldera::catalog::render_table(c.db(), spec, table_format, query_declarations());
      return 0;
    }
    if (*params) {
      std::cout << (params_format == "json" ? parameter_listing_json() : caldera::format_parameter_listing());
      return 0;
    }
    if (*run) {
      args.progress = !no_progress;
      return run_command(args, argv);
    }
    if (*resume) {
      args.progress = !no_progress;
      return resume_command(args, resume_id, argv);
    }
  } catch (const caldera::Interrupted& e) {
    std::cerr << "caldera: " << e.what()
              << (*task ? "; the task requeues itself, or the next `caldera submit` resumes it\n"
                        : "; resume with `caldera run` or `caldera resume`\n");
    return 128 + e.signal();
  } catch (const caldera::InputError& e) {
    std::cerr << "caldera: error: " << e.what() << '\n';
    return 2;
  } catch (const caldera::RunError& e) {
    // Only a command that runs runs has a run that failed; the others say what failed.
    std::cerr << "caldera: " << (*run || *resume || *task ? "run" : app.get_subcommands().front()->get_name())
              << " failed: " << e.what() << '\n';
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "caldera: " << (*run || *resume || *task ? "run" : app.get_subcommands().front()->get_name())
              << " failed: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "caldera: internal error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
