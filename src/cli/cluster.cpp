#include "cli/cluster.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <regex>
#include <set>

#include "catalog/catalog.hpp"
#include "core/error.hpp"
#include "io/files.hpp"
#include "study/execute.hpp"
#include "study/identity.hpp"
#include "study/run_state.hpp"
#include "study/runner.hpp"
#include "study/signals.hpp"
#include "study/slurm.hpp"
#include "study/study.hpp"
#include "study/sync.hpp"

namespace caldera::cli {
namespace fs = std::filesystem;

namespace {

/// "20261213T213301Z": a submission's folder name, sortable.
std::string stamp() {
  std::string t = catalog::utc_now();  // 2026-12-13T21:33:01.123Z
  std::string s;
  for (const char c : t.substr(0, 19)) {
    if (c != '-' && c != ':') s += c;
  }
  return s + "Z";
}

// Characters a path may not hold in the batch script: the shell's, and the '%' and '#' that
// sbatch's #SBATCH lines expand or read as a comment.
bool has_space(const std::string& s) { return s.find_first_of(" \t\n'\"\\$`%#") != std::string::npos; }

/// The folders `path` and those above it that do not exist yet: what creating `path` makes, for
/// taking it back.
std::vector<fs::path> missing_folders(const fs::path& path) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (fs::path p = fs::absolute(path, ec).lexically_normal(); !p.empty() && !fs::exists(p, ec);
       p = p.parent_path()) {
    out.push_back(p);
    if (p == p.parent_path()) break;
  }
  return out;
}

}  // namespace

void sync_quietly(catalog::Catalog& catalog, const std::string& study) {
  {
    catalog::Statement q = catalog.db().prepare("SELECT 1 FROM runs WHERE slurm_job IS NOT NULL LIMIT 1");
    if (!q.step()) return;  // nothing ever ran away from the catalogue
  }
  if (catalog.read_only()) {
    // What the run directories hold can be taken in only by someone who may write the catalogue.
    std::cerr
        << "caldera: note: " << catalog.db().path()
        << " is read-only here, so the runs that ran away from it (Slurm) are shown as it last recorded "
           "them; `caldera sync` where it can be written takes in their run directories\n";
    return;
  }
  const SyncReport r = sync_catalog(catalog, study);
  for (const std::string& p : r.problems) std::cerr << "caldera: sync: " << p << '\n';
}

void check_study_name(catalog::Catalog& catalog, const std::string& study, const std::string& command) {
  const bool path_like = study.find('/') != std::string::npos ||
                         (study.size() > 5 && study.compare(study.size() - 5, 5, ".toml") == 0);
  if (!path_like || !catalog.runs_of(study).empty()) return;
  throw InputError(
      "caldera " + command + " " + study + ": expected a study's name (its study.name, by default " +
      "the file's name without .toml, such as '" + fs::path(study).stem().string() + "'), not its file");
}

void check_study_known(catalog::Catalog& catalog, const std::string& path, const std::string& study,
                       const std::string& command) {
  if (study.empty() || !catalog.runs_of(study).empty()) return;
  std::string names;
  catalog::Statement n = catalog.db().prepare("SELECT DISTINCT study FROM study_runs ORDER BY study");
  while (n.step()) names += (names.empty() ? "" : ", ") + n.text(0);
  throw InputError("caldera " + command + " " + study + ": no study '" + study + "' in " + path +
                   (names.empty() ? " (it has none yet)" : "; its studies: " + names));
}

int sync_command(const std::string& path, const std::string& study) {
  catalog::Catalog catalog = catalog::Catalog::open_existing(path);
  check_study_name(catalog, study, "sync");
  check_study_known(catalog, path, study, "sync");
  const SyncReport r = sync_catalog(catalog, study);
  for (const std::string& line : r.ingested) std::printf("ingested  %s\n", line.c_str());
  for (const std::string& p : r.problems) std::printf("problem   %s\n", p.c_str());
  std::printf("sync: %zu ingested, %zu unchanged, %zu not taken in\n", r.ingested.size(), r.unchanged,
              r.problems.size());
  return 0;
}

int task_command(const std::vector<std::string>& run_dirs) {
  install_stop_handlers();
  int status = 0;
  for (const std::string& dir : run_dirs) {
    const std::string file = (fs::path(dir) / "run.toml").string();
    if (!fs::exists(file))
      throw InputError(file + ": missing: `caldera submit` writes each run's study file there");
    const std::vector<Study> runs = expand_study(file);
    // The study file must still be the run's that `caldera submit` wrote here: an edited one
    // would run another run in this one's folder, which `caldera sync` then refuses. The file
    // names its run (a comment line); one an older build wrote, by the folder's record if any.
    std::string written_for;
    {
      std::ifstream in(file, std::ios::binary);
      written_for =
          run_written_for(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
    }
    if (written_for.empty()) {
      if (const std::optional<RunState> state = read_run_state(dir)) written_for = state->record.id;
    }
    if (!written_for.empty()) {
      const std::string now =
          runs.size() == 1 ? run_id(runs.front().params) : std::to_string(runs.size()) + " runs (a sweep)";
      if (now != written_for) {
        std::cerr << "caldera: error: " << file << ": its parameters are now those of "
                  << (runs.size() == 1 ? "run " : "") << now << ", not of run " << written_for
                  << " (the file was changed after the run was submitted); restore it, or submit the changed "
                     "study as a new run\n";
        status = 2;  // bad input; the task's other runs still run
        continue;
      }
    }
    ExecuteOptions options;
    options.output = dir;
    options.record_in_run_dir = true;
    options.notice = [](const std::string& text) { std::cerr << "caldera: " << text << '\n'; };
    options.report = [&](const RunReport& r) {
      switch (r.outcome) {
        case Outcome::executed:
          std::printf("run %s: done, results %s\n", r.id.c_str(), r.results_file.c_str());
          break;
        case Outcome::cache_hit:
          std::printf("run %s: done before; not run again\n", r.id.c_str());
          break;
        case Outcome::running_elsewhere:
          std::printf("run %s: another process holds its directory; skipped\n", r.id.c_str());
          break;
        default:
          std::printf("run %s: %s\n", r.id.c_str(), r.error.c_str());
          break;
      }
      std::fflush(stdout);
    };
    try {
      execute_study(runs, options);
    } catch (const Interrupted&) {
      throw;  // the rest of the task's runs wait for the requeued task
    } catch (const RunError& e) {
      std::cerr << "caldera: run failed: " << e.what() << '\n';
      status = std::max(status, 1);  // the task's other runs still run (a refusal's 2 stays)
    }
  }
  return status;
}

int submit_command(const SubmitArgs& args) {
  if (args.runs_per_task < 1) throw InputError("--runs-per-task: expected at least 1");
  const long limit = slurm::time_limit_seconds(args.time);
  if (limit < 0) {
    throw InputError(
        "--time: expected a time limit as sbatch takes it (minutes, minutes:seconds, hours:minutes:seconds, "
        "days-hours, days-hours:minutes or days-hours:minutes:seconds), got '" +
        args.time + "'");
  }
  if (limit <= args.signal_lead + 60) {
    // The SIGTERM would come before a task does any work, and every requeue would repeat it.
    throw InputError(
        "--time: expected more than --signal-lead + 60 s = " + std::to_string(args.signal_lead + 60) +
        " s, got '" + args.time + "' (" + std::to_string(limit) + " s)");
  }
  // Each goes into a line of the batch script: one line each, and the forms sbatch takes.
  // (A prologue's shell line may hold a tab.)
  const auto one_line = [](const std::string& flag, const std::string& value) {
    if (std::any_of(value.begin(), value.end(), [&flag](char c) {
          const auto u = static_cast<unsigned char>(c);
          return (u < 0x20 && !(c == '\t' && flag == "--prologue")) || u == 0x7f;
        }))
      throw InputError(flag + ": expected one line without control characters, got '" + value + "'");
  };
  one_line("--mem", args.memory);
  if (!args.memory.empty() &&
      !std::regex_match(args.memory, std::regex("[0-9]+([KMGT]B?)?", std::regex::icase))) {
    throw InputError(
        "--mem: expected a size as sbatch --mem takes it (a whole number, optionally with K, M, G "
        "or T, such as 4G), got '" +
        args.memory + "'");
  }
  for (const std::string& o : args.slurm_options) {
    one_line("--slurm-option", o);
    if (o.size() < 2 || o[0] != '-')
      throw InputError("--slurm-option: expected an sbatch option such as --partition=long, got '" + o + "'");
  }
  for (const std::string& line : args.prologue) one_line("--prologue", line);
  const std::vector<Study> runs = expand_study(args.path, args.overrides);
  for (const Study& run : runs) check_name_for_slurm(run);
  // The same checks of the catalogue's and the output's paths as `caldera run` and a real
  // submit make, so that a dry run refuses what they would.
  catalog::check_catalogue_path(args.catalog);
  if (!args.output.empty() && fs::exists(args.output) && !fs::is_directory(args.output))
    throw InputError("--output " + args.output + ": is a file; expected a folder for the run directories");
  // A study's own numerics.threads wins over the tasks' CPUs (OMP_NUM_THREADS): say so where
  // they differ, since the CPUs asked for would then sit idle or be oversubscribed.
  // (0, every core, follows OMP_NUM_THREADS and so --cpus.) Said once, for the first such run.
  for (const Study& run : runs) {
    if (!run.params.is_set("numerics.threads")) continue;
    const std::int64_t threads = run.params.integer("numerics.threads");
    if (threads == 0 || threads == args.cpus) continue;
    std::cerr << "caldera: note: " << run.params.origin("numerics.threads").where()
              << " sets numerics.threads = " << threads << ", which "
              << (runs.size() == 1 ? "the run" : "such a run") << " uses instead of the --cpus " << args.cpus
              << " each task is given\n";
    break;
  }
  const fs::path workdir = fs::current_path();
  const fs::path base =
      fs::absolute(args.output.empty() ? fs::path("runs") : fs::path(args.output)).lexically_normal();
  if (has_space(base.string()) || has_space(workdir.string()))
    throw InputError(
        base.string() +
        ": run directories for Slurm tasks may not contain spaces, quotes, '%' or '#' (nor may the "
        "working directory)");

  // The catalogue as it stands: a dry run only reads it (when there is one).
  std::optional<catalog::Catalog> catalog;
  if (!args.dry_run) {
    catalog.emplace(args.catalog);
  } else if (fs::exists(args.catalog) && fs::file_size(args.catalog) > 0) {
    catalog.emplace(args.catalog, catalog::Access::read_only);
    // What a real submit would see: the run directories' records taken in first, here into a
    // copy of the catalogue in memory, which the file never sees.
    catalog->db().copy_into_memory();
    catalog->db().exec("PRAGMA query_only = 0");
    for (const std::string& p : sync_catalog(*catalog).problems) std::cerr << "caldera: sync: " << p << '\n';
  }
  if (catalog && !args.dry_run) sync_quietly(*catalog);

  std::vector<std::string> jobs;
  if (catalog) {
    catalog::Statement q =
        catalog->db().prepare("SELECT DISTINCT slurm_job FROM runs WHERE slurm_job IS NOT NULL");
    while (q.step()) jobs.push_back(q.text(0));
  }
  std::string slurm_error;
  const std::map<std::string, slurm::TaskState> states = slurm::task_states(jobs, &slurm_error);
  // Without Slurm's word on the earlier tasks, a run could be submitted twice.
  if (!slurm_error.empty())
    throw RunError("Slurm does not say what became of the earlier tasks: " + slurm_error);

  struct Chosen {
    const Study* run;
    std::string id, dir;
  };
  std::vector<Chosen> chosen;
  std::size_t done = 0, queued = 0;
  for (const Study& run : runs) {
    const std::string id = run_id(run.params);
    std::optional<catalog::RunRow> row = catalog ? catalog->find(id) : std::nullopt;
    // The run is this study's too, whether it is submitted now or was done or queued before.
    if (row && !args.dry_run) catalog->add_to_study(id, run.name);
    if (row && row->status == "done") {
      ++done;
      continue;
    }
    if (row && !row->slurm_job.empty()) {
      const auto it = states.find(row->slurm_job + "_" + std::to_string(row->slurm_task));
      if (it != states.end() && slurm::active(it->second.state)) {
        std::printf("run %s: already in Slurm as %s_%lld (%s); not submitted again\n", id.c_str(),
                    row->slurm_job.c_str(), static_cast<long long>(row->slurm_task),
                    it->second.state.c_str());
        ++queued;
        continue;
      }
    }
    if (row && row->slurm_job.empty() && row->status == "running" &&
        ((row->host == catalog::this_host() && catalog::process_alive(row->pid)) ||
         (row->host != catalog::this_host() && catalog::age_seconds(row->heartbeat_at) < 60))) {
      std::printf("run %s: running in another caldera process (%s:%lld); not submitted\n", id.c_str(),
                  row->host.c_str(), static_cast<long long>(row->pid));
      ++queued;
      continue;
    }
    // A run catalogued before keeps its directory (its checkpoints are there), made absolute
    // against this working directory, where a relative one was made.
    const std::string dir = row && !row->run_dir.empty()
                                ? fs::absolute(row->run_dir).lexically_normal().string()
                                : (base / id).string();
    if (has_space(dir)) throw InputError(dir + ": a run directory may not contain spaces or quotes");
    chosen.push_back({&run, id, dir});
  }
  if (chosen.empty()) {
    std::printf("nothing to submit: of %zu runs, %zu done and %zu in Slurm or another process already\n",
                runs.size(), done, queued);
    return 0;
  }

  const std::size_t per = static_cast<std::size_t>(args.runs_per_task);
  const std::size_t tasks = (chosen.size() + per - 1) / per;
  std::string manifest;
  for (std::size_t t = 0; t < tasks; ++t) {
    for (std::size_t k = t * per; k < std::min(chosen.size(), (t + 1) * per); ++k)
      manifest += (k == t * per ? "" : " ") + chosen[k].dir;
    manifest += "\n";
  }
  // Each submission has a folder of its own, made exclusively (two submits in one second get two).
  const std::string stem = runs.front().name + "-" + stamp();
  fs::path folder = workdir / "slurm" / stem;
  slurm::ArrayJob job;
  job.workdir = workdir.string();
  job.name = "caldera-" + runs.front().name;
  job.tasks = tasks;
  job.time = args.time;
  job.cpus = args.cpus;
  job.memory = args.memory;
  job.signal_lead = args.signal_lead;
  job.options = args.slurm_options;
  job.prologue = args.prologue;
  const auto place = [&](const fs::path& f) {
    // The tasks run a copy of this binary kept with the submission, so that every task of it,
    // and every requeue, runs the same build, whatever is rebuilt meanwhile.
    job.caldera = (f / "caldera").string();
    job.manifest = (f / "tasks.txt").string();
    job.log_dir = (f / "logs").string();
  };
  place(folder);
  if (args.dry_run) {
    std::printf(
        "# %zu runs in %zu array tasks (%zu done, %zu in Slurm or another process already); the script %s "
        "would hold:\n",
        chosen.size(), tasks, done, queued, (folder / "job.sbatch").c_str());
    std::printf("%s", slurm::batch_script(job).c_str());
    std::printf("# and %s, one line per task:\n%s", job.manifest.c_str(), manifest.c_str());
    return 0;
  }
  std::error_code ec;
  std::vector<fs::path> made_folders = missing_folders(folder.parent_path());
  fs::create_directories(folder.parent_path(), ec);
  if (ec) throw RunError(folder.parent_path().string() + ": cannot create the folder: " + ec.message());
  for (int n = 2; !fs::create_directory(folder, ec); ++n) {
    if (ec || n > 1000)
      throw RunError(folder.string() + ": cannot create the submission folder" +
                     (ec ? ": " + ec.message() : ""));
    folder = workdir / "slurm" / (stem + "-" + std::to_string(n));
  }
  place(folder);
  const std::string script = slurm::batch_script(job);
  const std::string script_path = (folder / "job.sbatch").string();
  std::string id;  // the job's, once Slurm has it

  // What this submit adds, taken back if it fails before Slurm has the job: the runs new to the
  // catalogue, the run directories it made (holding only their run.toml), its folder, and the
  // folders above those that it made (slurm/, the runs' parent).
  std::vector<std::string> added_runs, made_dirs;
  // Best effort: a step that fails here leaves the rest, and the error that stopped the submit
  // is the one reported.
  const auto undo = [&] {
    std::error_code e;
    for (const std::string& run : added_runs) {
      try {
        catalog->withdraw(run);
      } catch (const std::exception&) {
      }
    }
    for (const std::string& d : made_dirs) {
      fs::remove(fs::path(d) / "run.toml", e);
      fs::remove(d, e);  // only if empty: nothing else is touched
    }
    fs::remove_all(folder, e);
    // The folders above, deepest first, each only if empty.
    std::sort(made_folders.begin(), made_folders.end(), [](const fs::path& a, const fs::path& b) {
      return std::distance(a.begin(), a.end()) > std::distance(b.begin(), b.end());
    });
    for (const fs::path& f : made_folders) fs::remove(f, e);
  };
  bool asked_slurm = false;  // past this, only sbatch's own refusal means no job was taken
  try {
    // Each run's directory and its own study file, which the task reads; --fresh discards what
    // earlier attempts left there.
    for (const Chosen& c : chosen) {
      if (catalog->add_run({c.id, c.run->name, c.run->path, c.dir, parameter_rows(c.run->params)}))
        added_runs.push_back(c.id);
      if (!fs::exists(c.dir, ec)) made_dirs.push_back(c.dir);
      for (const fs::path& f : missing_folders(fs::path(c.dir).parent_path())) made_folders.push_back(f);
      io::create_directories_durably(c.dir, "run directory");
      if (args.fresh) {
        catalog->forget_checkpoints(c.id);  // the records first: none may name a file gone
        remove_checkpoints((fs::path(c.dir) / "checkpoints").string());
        fs::remove(run_state_path(c.dir), ec);
        fs::remove(fs::path(c.dir) / "results.h5", ec);
        fs::remove(fs::path(c.dir) / "results.xdmf", ec);
      }
      const std::string file = (fs::path(c.dir) / "run.toml").string();
      if (!fs::exists(file)) io::write_file_durably(file, run_study_file(*c.run));
    }
    fs::create_directories(job.log_dir, ec);
    if (ec) throw RunError(job.log_dir + ": cannot create the folder: " + ec.message());
    fs::copy_file(fs::read_symlink("/proc/self/exe"), job.caldera, fs::copy_options::overwrite_existing, ec);
    if (ec) throw RunError(job.caldera + ": cannot copy the caldera binary there: " + ec.message());
    io::write_file_durably(job.manifest, manifest);
    io::write_file_durably(script_path, script);
    asked_slurm = true;
    std::string said;
    id = slurm::submit(script_path, &said);
    if (!said.empty()) std::cerr << "caldera: note: " << said << '\n';
  } catch (const std::exception& e) {
    if (asked_slurm && dynamic_cast<const slurm::SbatchRefused*>(&e) == nullptr)
      throw;  // a job may be queued
    undo();
    throw RunError(
        std::string(e.what()) +
        " (nothing was submitted; the catalogue's runs and the folders this submit had made are taken "
        "back)");
  }
  for (std::size_t k = 0; k < chosen.size(); ++k)
    catalog->set_slurm(chosen[k].id, id, static_cast<std::int64_t>(k / per), chosen[k].dir);
  std::printf(
      "submitted job %s: %zu runs in %zu array tasks (%zu done, %zu in Slurm or another process already)\n",
      id.c_str(), chosen.size(), tasks, done, queued);
  std::printf("script %s\nlogs   %s/\n", script_path.c_str(), job.log_dir.c_str());
  return 0;
}

}  // namespace caldera::cli
