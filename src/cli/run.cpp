// `caldera run` and `caldera resume`: a study's runs in this process, or in `--jobs` worker
// processes that share the catalogue.

#include "cli/run.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "catalog/catalog.hpp"
#include "catalog/paths.hpp"
#include "cli/cluster.hpp"
#include "cli/inspect.hpp"
#include "cli/progress.hpp"
#include "cli/report.hpp"
#include "cli/workers.hpp"
#include "core/error.hpp"
#include "core/text_file.hpp"
#include "study/execute.hpp"
#include "study/identity.hpp"
#include "study/runner.hpp"
#include "study/signals.hpp"
#include "study/study.hpp"

namespace caldera::cli {
namespace {

/// Starts `jobs` copies of this command (without --jobs) and waits for them all; they share the
/// catalogue, so each claims different runs. Their reports go to /dev/null: the parent reports
/// from the catalogue afterwards. A run that one copy fails is not taken again by another
/// (--failed-since, the time the copies start). Returns whether every copy exited cleanly.
/// The copies share the cores (start_workers): without that, two copies of all cores each took
/// 2.9 times as long for a study on two cores as one process did.
bool run_copies(int jobs, char** argv) {
  std::vector<std::string> words = arguments_without(argv, {"--jobs", "-j"});
  words.push_back("--no-progress");
  words.push_back("--failed-since=" + caldera::catalog::utc_now());
  // A failure that the catalogue holds, the report tells; one it does not (a refusal, a
  // catalogue error) the worker said, and the exit status says there was one.
  return wait_workers(start_workers(std::vector<WorkerSpec>(jobs, WorkerSpec{words, "", ""}))).all_ok;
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

}  // namespace

int run_command(const RunArgs& args, char** argv) {
  if (!args.failed_since.empty() && !is_utc_time(args.failed_since)) {
    throw caldera::InputError("--failed-since " + args.failed_since +
                              ": expected a UTC time such as 2026-12-14T02:00:00.000Z");
  }
  const std::vector<caldera::Study> runs = caldera::expand_study(args.path, args.overrides);
  if (args.catalog != "none") caldera::catalog::check_catalogue_path(args.catalog);
  for (const auto& [flag, path] :
       {std::pair{"--output", &args.output}, std::pair{"--catalog", &args.catalog}}) {
    if (!caldera::is_utf8(*path)) {
      throw caldera::InputError(std::string(flag) + " " + *path +
                                ": expected a path in UTF-8 (the catalogue and its JSON record it)");
    }
  }
  // From here a stop signal is a request to stop (a checkpoint, a record); before, nothing was
  // begun, and it ends the process as it would any (a study file that is a FIFO blocks its open).
  caldera::install_stop_handlers();
  // --output names a folder (a run's, or a sweep's parent of them): a file there cannot be one.
  if (args.output != "none" && !args.output.empty() && std::filesystem::exists(args.output) &&
      !std::filesystem::is_directory(args.output)) {
    throw caldera::InputError("--output " + args.output + ": is a file; expected a folder for the results");
  }
  if (args.output != "none" && !args.dry_run) {
    // The run's folder must be one this process can make: the nearest folder on the way to it
    // that exists is a folder, and writable. Found now, before the catalogue is written (as
    // `--output afile/sub` or a read-only parent otherwise were, when the run started).
    const std::filesystem::path wanted(args.output.empty() ? std::string("runs") : args.output);
    std::filesystem::path up = wanted;
    std::error_code ec;
    while (!up.empty() && !std::filesystem::exists(up, ec)) up = up.parent_path();
    if (up.empty()) up = ".";
    const std::string named = args.output.empty() ? "the runs' folder, runs," : "--output " + args.output;
    if (!std::filesystem::is_directory(up, ec)) {
      throw caldera::InputError(
          named + ": " + up.string() +
          " is a file; expected a folder (or a path of folders to make) for the results");
    }
    if (access(up.c_str(), W_OK | X_OK) != 0) {
      throw caldera::InputError(named + ": cannot write in " + up.string() + " (" + std::strerror(errno) +
                                "); give --output a folder you can write");
    }
  }
  bool workers_ok = true;
  std::set<std::string> done_before;  // with --jobs: the runs the catalogue held done already
  // A worker (--failed-since) never starts workers of its own, whatever its words say.
  if (args.jobs > 1 && !args.dry_run && args.failed_since.empty()) {
    if (args.catalog == "none")
      throw caldera::InputError("--jobs: expected a catalogue to share (not --catalog none)");
    if (std::filesystem::exists(args.catalog) && std::filesystem::file_size(args.catalog) > 0) {
      caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(args.catalog);
      caldera::cli::sync_quietly(c);  // a run a Slurm task finished is done before, as a worker will find it
      for (const caldera::Study& run : runs) {
        const std::string id = caldera::run_id(run.params);
        if (const auto row = c.find(id); row && row->status == "done") done_before.insert(id);
      }
    }
    workers_ok = run_copies(args.jobs, argv);
    if (const int sig = caldera::pending_stop_signal(); sig != 0) {
      throw caldera::Interrupted(sig, std::string("interrupted by ") + caldera::signal_name(sig) +
                                          "; the worker processes checkpointed their runs");
    }
  }
  if (args.dry_run) {
    // What a run would do, from the catalogue if there is one, opened read only: another
    // program's database and a newer schema are refused as every command refuses them, and an
    // older schema is upgraded in a copy in memory; nothing is written, whoever's file it is.
    std::vector<std::string> ids, plans, statuses;
    std::optional<caldera::catalog::Catalog> catalog;
    if (args.catalog != "none" && std::filesystem::exists(args.catalog) &&
        std::filesystem::file_size(args.catalog) > 0)
      catalog.emplace(args.catalog, caldera::catalog::Access::read_only);
    std::size_t to_run = 0;
    for (const caldera::Study& run : runs) {
      ids.push_back(caldera::run_id(run.params));
      std::string status = "new";
      std::int64_t attempts = 0;
      if (catalog) {
        caldera::catalog::Statement q =
            catalog->db().prepare("SELECT status, attempts, slurm_job FROM runs WHERE id = ?1");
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
      std::cout << json_text(out) << '\n';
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
  options.execute = args.jobs <= 1 || !args.failed_since.empty();  // with --jobs the copies executed
  options.done_before = done_before;
  options.fresh = args.fresh;
  options.resume_any = args.resume_any;
  options.without_slurm = args.without_slurm;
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
      if (r.outcome == caldera::Outcome::failed || r.outcome == caldera::Outcome::not_run ||
          r.outcome == caldera::Outcome::running_elsewhere) {
        // A sweep's runs that gave no results are in the array too, with why.
        nlohmann::ordered_json out;
        out["id"] = r.id;
        out["study"] = r.run->name;
        out["file"] = r.run->path;
        out["status"] = r.outcome == caldera::Outcome::failed    ? "failed"
                        : r.outcome == caldera::Outcome::not_run ? "not run"
                                                                 : "running elsewhere";
        if (!r.run->swept.empty()) {
          nlohmann::ordered_json swept = nlohmann::ordered_json::object();
          for (const auto& [key, value] : r.run->swept) swept[key] = to_json(value);
          out["swept"] = swept;
        }
        if (!r.error.empty()) out["error"] = r.error;
        all.push_back(out);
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
        std::printf("run     %s: %s; skipped\n", r.id.c_str(),
                    r.error.empty() ? "running in another process" : r.error.c_str());
        break;
      case caldera::Outcome::failed:
        std::printf("run     %s: failed: %s\n", r.id.c_str(), r.error.c_str());
        break;
      case caldera::Outcome::not_run:
        std::printf("run     %s: not run (%s)\n", r.id.c_str(), r.error.c_str());
        break;
    }
  };
  const auto print_json = [&] {
    // One run prints one object; a sweep prints the array of its runs.
    if (args.format == "json")
      std::cout << json_text(runs.size() == 1 && all.size() == 1 ? all.front() : all) << '\n';
  };
  try {
    caldera::execute_study(runs, options);
  } catch (const caldera::RunsFailed&) {
    // A --jobs worker's failures are in the catalogue, or it said them itself, and the --jobs
    // process reports every run's from there, once. A sweep's runs that finished are printed
    // still; the exit status says some did not.
    if (args.failed_since.empty()) {
      print_json();
      throw;
    }
    return 1;
  }
  if (!workers_ok) {
    throw caldera::RunError("--jobs: a worker process ended with an error (its message is above)");
  }
  print_json();
  return 0;
}

int resume_command(RunArgs args, const std::string& id, char** argv) {
  std::string dir, full;
  {
    caldera::catalog::Catalog c = caldera::catalog::Catalog::open_existing(args.catalog);
    full = resolve_run(c, args.catalog, id);
    const std::optional<caldera::catalog::RunRow> row = c.find(full);
    if (row->status == "done")
      throw caldera::InputError(args.catalog + ": run " + full + " is done; nothing to resume");
    if (row->run_dir.empty())
      throw caldera::InputError(args.catalog + ": run " + full +
                                " writes no files, so it has no checkpoints");
    // A relative folder is found beside the catalogue first, as for every recorded path: a
    // resume need not start from the folder the run was started in.
    dir = caldera::catalog::recorded_path(args.catalog, row->run_dir);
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

}  // namespace caldera::cli
