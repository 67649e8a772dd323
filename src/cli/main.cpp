// The `caldera` command: parses arguments, calls one function per subcommand, and turns errors
// into messages and exit codes (0 done, 1 the run failed, 2 bad input).

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "cli/cluster.hpp"
#include "cli/estimate.hpp"
#include "cli/inspect.hpp"
#include "cli/report.hpp"
#include "cli/run.hpp"
#include "cli/verify.hpp"
#include "core/error.hpp"
#include "core/params.hpp"
#include "study/estimate.hpp"
#include "study/measure.hpp"
#include "study/signals.hpp"

namespace cli = caldera::cli;

namespace {

/// The keys `estimate --along` and `--against` take, as study/estimate.hpp declares them.
std::vector<std::string> limit_key_names() {
  std::vector<std::string> out;
  for (const caldera::LimitKey& k : caldera::limit_keys()) out.push_back(k.key);
  return out;
}
std::vector<std::string> shortcut_key_names() {
  std::vector<std::string> out;
  for (const auto& [key, reference] : caldera::shortcut_keys()) out.push_back(key);
  return out;
}

/// "a (what a is), b (what b is) or c (what c is)", for an option's help.
std::string listed(const std::vector<std::pair<std::string, std::string>>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    out += (i == 0                  ? ""
            : i + 1 == items.size() ? " or "
                                    : ", ") +
           items[i].first + " (" + items[i].second + ")";
  }
  return out;
}
std::vector<std::pair<std::string, std::string>> limit_key_help() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const caldera::LimitKey& k : caldera::limit_keys()) out.emplace_back(k.key, "towards " + k.limit);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  // An empty --output would mean the default without saying so.
  const CLI::Validator kNotEmpty(
      [](const std::string& v) {
        return v.empty() ? std::string("expected a folder, got an empty path") : std::string();
      },
      "PATH");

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

  CLI::App* estimate = app.add_subcommand("estimate",
                                          "Each done run's dx error estimate, from the runs the same but for "
                                          "scene.dx (with --along, its speed's; with --against, what a "
                                          "shortcut cost it)");
  std::string estimate_expr, estimate_format = "table", estimate_metrics = "theta,theta_extent";
  estimate->add_option("expr", estimate_expr, "Which runs, as for query (empty: every done run)");
  CLI::Option* estimate_metrics_opt = estimate->add_option(
      "--metrics,--thetas", estimate_metrics,
      "The metrics to estimate besides the F/F0 curve (comma-separated; default theta,theta_extent; "
      "e.g. snapshot_1.theta, theta_velocity, Fy_final_ratio), each in its own unit");
  estimate->add_option("--format", estimate_format, "table, csv, json or markdown")
      ->check(CLI::IsMember({"table", "csv", "json", "markdown"}));
  estimate->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db)");
  std::string estimate_against;
  CLI::Option* estimate_against_opt =
      estimate
          ->add_option("--against", estimate_against,
                       "Instead of the dx estimate, each run's measured difference from its reference run, "
                       "the same but for this shortcut's key: " +
                           listed(caldera::shortcut_keys()))
          ->check(CLI::IsMember(shortcut_key_names()));
  std::string estimate_along = "scene.dx";
  estimate
      ->add_option(
          "--along", estimate_along,
          "The series the estimate extrapolates along (default scene.dx): " + listed(limit_key_help()))
      ->check(CLI::IsMember(limit_key_names()))
      ->excludes(estimate_against_opt);

  CLI::App* run = app.add_subcommand("run", "Run a study's stages and print its metrics");
  cli::RunArgs args;
  run->add_option("study", args.path, "Study file (TOML)")->required();
  run->add_option("--set", args.overrides, "Override a parameter: key=value (repeatable)");
  run->add_option("--format", args.format, "Output: text or json")->check(CLI::IsMember({"text", "json"}));
  run->add_option(
         "--output", args.output,
         "Directory for results.h5 and results.xdmf (default runs/<run id>; for a sweep, DIR/<run id>; "
         "'none' writes no files)")
      ->check(kNotEmpty);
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
                "Discard the checkpoints of the runs not done and start them from their first stage "
                "(instead of resuming interrupted ones); a done run stays a cache hit");
  run->add_flag(
      "--without-slurm", args.without_slurm,
      "Run the runs given to Slurm without asking it whether their tasks are queued or running (for a "
      "catalogue taken off its cluster, whose jobs will not run again)");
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
  resume->add_flag("--without-slurm", args.without_slurm,
                   "Resume a run given to Slurm without asking it whether its task is queued or running");

  CLI::App* submit = app.add_subcommand("submit", "Submit a study's runs that are not done as a Slurm job array");
  cli::SubmitArgs submit_args;
  submit->add_option("study", submit_args.path, "Study file (TOML)")->required();
  submit->add_option("--set", submit_args.overrides, "Override a parameter: key=value (repeatable)");
  submit->add_option("--catalog", submit_args.catalog, "The run catalogue (default ./caldera.db)");
  submit
      ->add_option("--output", submit_args.output,
                   "Where the run directories go (default ./runs; each run in DIR/<run id>)")
      ->check(kNotEmpty);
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

  CLI::App* verify = app.add_subcommand(
      "verify",
      "Run a study's done runs again and check that this build reproduces them bit for bit (the "
      "catalogue is not written)");
  cli::VerifyArgs verify_args;
  verify->add_option("study", verify_args.path, "Study file (TOML)")->required();
  verify->add_option("--set", verify_args.overrides, "Override a parameter: key=value (repeatable)");
  verify->add_option("--catalog", verify_args.catalog, "The run catalogue (default ./caldera.db)");
  verify
      ->add_option("--format", verify_args.format,
                   "Output: text, json, or jsonl (one line of JSON a run, as each is verified)")
      ->check(CLI::IsMember({"text", "json", "jsonl"}));
  verify
      ->add_option("--jobs,-j", verify_args.jobs,
                   "Runs verified at once, each in a worker process (default 1; the cores are shared out)")
      ->check(CLI::Range(1, 1024));
  verify
      ->add_option("--keep", verify_args.keep,
                   "Keep the reruns' results in DIR/<run id> (default: a temporary folder, removed)")
      ->check(kNotEmpty);
  verify->add_option(
      "--run", verify_args.only,
      "Only this run of the study: its id or a prefix of it (repeatable; default: every done run)");
  verify->add_flag("--worker-of-jobs", verify_args.worker)->group("");  // what --jobs starts; not for users
  bool verify_no_progress = false;
  verify->add_flag("--no-progress", verify_no_progress, "Never show the progress line");

  CLI::App* task = app.add_subcommand("task", "Run runs recorded in their own directories (what a Slurm array task runs)");
  std::vector<std::string> task_dirs;
  task->add_option("run_dirs", task_dirs, "Run directories, each holding the run.toml caldera submit wrote")->required();

  CLI::App* sync = app.add_subcommand("sync", "Take into the catalogue what runs recorded in their own directories");
  std::string sync_study;
  sync->add_option("study", sync_study, "Only this study (its study.name)");
  sync->add_option("--catalog", catalog_path, "The run catalogue (default ./caldera.db)");

  // A mistyped command (`caldera rn`) is named, with the commands there are, rather than read as
  // a missing one.
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands({})) {
      known = known || sub->check_name(argv[1]);
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "caldera: error: '" << argv[1] << "': no such command; the commands are " << names
                << " (caldera --help)\n";
      return 2;
    }
  }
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
    if (*query) return cli::query_command(catalog_path, query_expr, query_columns, query_format);
    if (*status) return cli::status_command(catalog_path, status_study);
    if (*submit) return cli::submit_command(submit_args);
    if (*task) return cli::task_command(task_dirs);
    if (*sync) return cli::sync_command(catalog_path, sync_study);
    if (*show) return cli::show_command(catalog_path, show_id);
    if (*measure) {
      caldera::MeasureSettings settings;
      if (*measure_count_opt) settings.theta_count = measure_count;
      if (*measure_fraction_opt) settings.extent_fraction = measure_fraction;
      settings.strain = caldera::strain_measure(measure_strain);
      if (*measure_runs_opt) {
        const double at = *measure_at_opt ? measure_at : std::numeric_limits<double>::quiet_NaN();
        return cli::measure_runs_command(catalog_path, measure_expr, settings, at, measure_format);
      }
      return cli::measure_command(catalog_path, measure_run, settings, measure_format);
    }
    if (*estimate)
      return cli::estimate_command(catalog_path, estimate_expr, estimate_metrics,
                                   estimate_metrics_opt->count() > 0, estimate_format, estimate_against,
                                   estimate_along);
    if (*table) return cli::table_command(catalog_path, table_spec, table_format);
    if (*params) {
      std::cout << (params_format == "json" ? cli::parameter_listing_json()
                                            : caldera::format_parameter_listing());
      return 0;
    }
    if (*run) {
      args.progress = !no_progress;
      return cli::run_command(args, argv);
    }
    if (*resume) {
      args.progress = !no_progress;
      return cli::resume_command(args, resume_id, argv);
    }
    if (*verify) {
      verify_args.progress = !verify_no_progress;
      return cli::verify_command(verify_args, argv);
    }
  } catch (const caldera::Interrupted& e) {
    if (*verify) {
      std::cerr << "caldera: " << e.what() << "; the catalogue was not written\n";
      return 128 + e.signal();
    }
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
