// `caldera verify STUDY`: each done run of the study executed again in a folder of its own and
// compared with what the catalogue and its results file hold.

#include "cli/verify.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <system_error>

#include "catalog/catalog.hpp"
#include "catalog/paths.hpp"
#include "cli/progress.hpp"
#include "cli/report.hpp"
#include "cli/workers.hpp"
#include "core/error.hpp"
#include "study/identity.hpp"
#include "study/signals.hpp"
#include "study/study.hpp"
#include "study/verify.hpp"

namespace caldera::cli {
namespace {

namespace fs = std::filesystem;

/// A temporary folder for the reruns, removed with everything in it when this goes.
class ScratchFolder {
 public:
  ScratchFolder() {
    std::string pattern = (fs::temp_directory_path() / "caldera-verify-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      throw RunError(pattern + ": cannot create a temporary folder for the reruns (" +
                     std::error_code(errno, std::generic_category()).message() +
                     "); name one with --keep DIR");
    }
    path_ = pattern;
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  ~ScratchFolder() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

const char* verdict_name(Verdict v) {
  switch (v) {
    case Verdict::identical:
      return "identical";
    case Verdict::differs:
      return "differs";
    case Verdict::failed:
      return "failed";
    case Verdict::not_done:
      break;
  }
  return "not done";
}

/// At most this many differences are printed a run in text (JSON has them all).
constexpr std::size_t kShown = 20;

void print_verification(const Verification& v, const Study& run) {
  if (!run.swept.empty()) std::printf("sweep   %s\n", describe_swept(run).c_str());
  const Comparison& c = v.comparison;
  const std::string by = v.catalogued_by.empty() ? "" : " (catalogued by " + v.catalogued_by + ")";
  switch (v.verdict) {
    case Verdict::not_done:
      std::printf("run     %s: not verified: %s\n", v.id.c_str(),
                  v.status == "absent" ? "the catalogue does not hold it"
                                       : ("the catalogue holds it " + v.status + ", not done").c_str());
      return;
    case Verdict::failed:
      std::printf("run     %s: failed now, done in the catalogue%s: %s\n", v.id.c_str(), by.c_str(),
                  v.error.c_str());
      return;
    case Verdict::identical:
      std::printf(
          "run     %s: identical%s: %zu metrics, %zu load-curve samples and %zu snapshots, %zu numbers bit "
          "for bit\n",
          v.id.c_str(), by.c_str(), c.metrics, c.samples, c.snapshots, c.values);
      break;
    case Verdict::differs: {
      std::size_t differing = 0;
      for (const Difference& d : c.differences) differing += d.count;
      std::printf(
          "run     %s: differs%s: %zu of the %zu numbers compared (%zu metrics, %zu load-curve samples and "
          "%zu snapshots)\n",
          v.id.c_str(), by.c_str(), differing, c.values, c.metrics, c.samples, c.snapshots);
      if (!c.unreadable.empty()) std::printf("        %s\n", c.unreadable.c_str());
      for (std::size_t k = 0; k < c.differences.size() && k < kShown; ++k) {
        const Difference& d = c.differences[k];
        if (d.of == 1) {
          std::printf("        %-32s catalogued %.17g, now %.17g\n", d.what.c_str(), d.catalogued, d.now);
        } else {
          std::printf("        %-32s %zu of %zu differ; the first, [%zu]: catalogued %.17g, now %.17g\n",
                      d.what.c_str(), d.count, d.of, d.first, d.catalogued, d.now);
        }
      }
      if (c.differences.size() > kShown)
        std::printf("        and %zu more quantities that differ (--format json lists them all)\n",
                    c.differences.size() - kShown);
      break;
    }
  }
  if (!c.results_note.empty())
    std::printf("        results files not compared: %s\n", c.results_note.c_str());
  if (!c.new_metrics.empty()) {
    std::string names;
    for (const std::string& m : c.new_metrics) names += (names.empty() ? "" : ", ") + m;
    std::printf("        new in this build, not compared: %s\n", names.c_str());
  }
  if (!v.rerun_dir.empty() && v.verdict != Verdict::not_done)
    std::printf("        rerun in %s\n", v.rerun_dir.c_str());
}

nlohmann::ordered_json verification_json(const Verification& v, const Study& run) {
  nlohmann::ordered_json out;
  out["id"] = v.id;
  nlohmann::ordered_json swept = nlohmann::ordered_json::object();
  for (const auto& [key, value] : run.swept) swept[key] = to_json(value);
  out["swept"] = swept;
  out["verdict"] = verdict_name(v.verdict);
  out["status"] = v.status;
  if (v.verdict == Verdict::not_done) return out;
  out["catalogued_by"] = v.catalogued_by;
  if (!v.rerun_dir.empty() && v.verdict == Verdict::failed) out["rerun_dir"] = v.rerun_dir;
  if (v.verdict == Verdict::failed) {
    out["error"] = v.error;
    return out;
  }
  const Comparison& c = v.comparison;
  out["compared"] = {
      {"metrics", c.metrics}, {"samples", c.samples}, {"snapshots", c.snapshots}, {"values", c.values}};
  nlohmann::ordered_json differences = nlohmann::ordered_json::array();
  for (const Difference& d : c.differences) {
    differences.push_back({{"what", d.what},
                           {"count", d.count},
                           {"of", d.of},
                           {"first", d.first},
                           {"catalogued", d.catalogued},
                           {"now", d.now}});
  }
  out["differences"] = differences;
  out["new_metrics"] = c.new_metrics;
  if (!c.results_note.empty()) out["results_not_compared"] = c.results_note;
  if (!c.unreadable.empty()) out["results_unreadable"] = c.unreadable;
  if (!v.rerun_dir.empty()) out["rerun_dir"] = v.rerun_dir;
  return out;
}

Verdict verdict_of(const std::string& name) {
  if (name == "identical") return Verdict::identical;
  if (name == "differs") return Verdict::differs;
  if (name == "failed") return Verdict::failed;
  if (name == "not done") return Verdict::not_done;
  throw RunError("--jobs: a worker reported a verdict '" + name + "' that this build does not know");
}

/// A number as verification_json wrote it: JSON has no NaN, and writes one as null.
double number_of(const nlohmann::json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

/// What verification_json wrote, read back (a --jobs worker's line).
Verification verification_from_json(const nlohmann::json& j) {
  Verification v;
  v.id = j.at("id").get<std::string>();
  v.verdict = verdict_of(j.at("verdict").get<std::string>());
  v.status = j.at("status").get<std::string>();
  if (v.verdict == Verdict::not_done) return v;
  v.catalogued_by = j.at("catalogued_by").get<std::string>();
  v.rerun_dir = j.value("rerun_dir", std::string());
  if (v.verdict == Verdict::failed) {
    v.error = j.at("error").get<std::string>();
    return v;
  }
  Comparison& c = v.comparison;
  const nlohmann::json& compared = j.at("compared");
  c.metrics = compared.at("metrics").get<std::size_t>();
  c.samples = compared.at("samples").get<std::size_t>();
  c.snapshots = compared.at("snapshots").get<std::size_t>();
  c.values = compared.at("values").get<std::size_t>();
  for (const nlohmann::json& d : j.at("differences")) {
    Difference diff;
    diff.what = d.at("what").get<std::string>();
    diff.count = d.at("count").get<std::size_t>();
    diff.of = d.at("of").get<std::size_t>();
    diff.first = d.at("first").get<std::size_t>();
    diff.catalogued = number_of(d.at("catalogued"));
    diff.now = number_of(d.at("now"));
    c.differences.push_back(std::move(diff));
  }
  c.new_metrics = j.at("new_metrics").get<std::vector<std::string>>();
  c.results_note = j.value("results_not_compared", std::string());
  c.unreadable = j.value("results_unreadable", std::string());
  return v;
}

/// Reports each run's verification as it comes, in the format asked for, and the summary and
/// exit status at the end.
class Reporter {
 public:
  explicit Reporter(const VerifyArgs& args) : args_(args) {}

  void add(const Verification& v, const Study& run) {
    switch (v.verdict) {
      case Verdict::identical:
        ++identical_;
        break;
      case Verdict::differs:
        ++differs_;
        break;
      case Verdict::failed:
        ++failed_;
        break;
      case Verdict::not_done:
        ++not_done_;
        break;
    }
    if (args_.format == "json") {
      all_.push_back(verification_json(v, run));
    } else if (args_.format == "jsonl") {
      std::cout << json_text(verification_json(v, run), -1) << '\n' << std::flush;
      // A line lost (a full disk under a --jobs parent's folder) would be a run not reported.
      if (!std::cout) throw RunError("cannot write the report of run " + v.id + " to the standard output");
    } else {
      std::printf("\n");
      print_verification(v, run);
      std::fflush(stdout);
    }
  }

  /// On a stop signal: in JSON, the runs verified so far (in text and JSON lines each is out).
  void interrupted() const {
    if (args_.format == "json") std::cout << json_text(all_) << '\n';
  }

  /// The summary; 0 when every done run is reproduced, else throws RunError.
  int finish(std::size_t runs) const {
    if (args_.worker) return 0;  // the parent sums up every worker's runs
    if (args_.format == "json") {
      std::cout << json_text(all_) << '\n';
    } else if (args_.format == "text") {
      std::printf("\nverify  %zu run%s: %zu identical, %zu differing, %zu failed now, %zu not done\n", runs,
                  runs == 1 ? "" : "s", identical_, differs_, failed_, not_done_);
    }
    if (differs_ + failed_ > 0) {
      const std::size_t done = identical_ + differs_ + failed_;
      throw RunError(std::to_string(differs_) + " of the " + std::to_string(done) + " done runs " +
                     (differs_ == 1 ? "differs" : "differ") + " from the catalogue and " +
                     std::to_string(failed_) + " failed now" +
                     (failed_ > 0 ? " (each one's error is above)" : ""));
    }
    if (identical_ == 0) {
      throw RunError("none of the " + std::to_string(runs) + " runs of " + args_.path + " is done in " +
                     args_.catalog + "; nothing was verified");
    }
    return 0;
  }

 private:
  const VerifyArgs& args_;
  nlohmann::ordered_json all_ = nlohmann::ordered_json::array();
  std::size_t identical_ = 0, differs_ = 0, failed_ = 0, not_done_ = 0;
};

Interrupted stopped(int sig, const std::string& after) {
  return Interrupted(sig, std::string("interrupted by ") + signal_name(sig) + after);
}

/// The done runs shared out, in turn, among --jobs copies of this command, each of which
/// verifies its share and writes one line of JSON a run to a file this one reads as they come.
/// Reports in the study's order, each run as soon as it and every run before it are verified.
int verify_in_workers(const VerifyArgs& args, char** argv, const std::vector<Study>& runs,
                      const std::vector<std::string>& ids, const std::vector<CataloguedRun>& catalogued,
                      Reporter& reporter) {
  std::vector<std::optional<Verification>> got(runs.size());
  std::vector<std::size_t> done;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    if (catalogued[k].status == "done") {
      done.push_back(k);
    } else {
      got[k] = verify_run(runs[k], catalogued[k], "", nullptr);  // not done: nothing runs
    }
  }
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(args.jobs), done.size());
  ScratchFolder lines;
  std::vector<WorkerSpec> workers(n);
  // The workers' words, from what was parsed (not this process's words, which may say --jobs or
  // --run in any of the forms the parser takes).
  std::vector<std::string> words = {argv[0], "verify", args.path, "--catalog", args.catalog};
  for (const std::string& o : args.overrides) words.insert(words.end(), {"--set", o});
  if (!args.keep.empty()) words.insert(words.end(), {"--keep", args.keep});
  for (const char* w : {"--no-progress", "--format", "jsonl", "--worker-of-jobs"}) words.emplace_back(w);
  for (std::size_t w = 0; w < n; ++w) {
    workers[w].words = words;
    workers[w].stdout_path = (lines.path() / ("worker-" + std::to_string(w) + ".jsonl")).string();
    workers[w].stderr_path = (lines.path() / ("worker-" + std::to_string(w) + ".err")).string();
  }
  // What a worker said on its standard error (a warning, the error that stopped it), said here
  // as its own; not when a stop signal stopped them all, which this says once.
  const auto relay_errors = [&] {
    for (const WorkerSpec& w : workers) {
      std::ifstream in(w.stderr_path, std::ios::binary);
      const std::string said((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (!said.empty()) std::cerr << said;  // (an empty rdbuf would set cerr's failbit)
    }
    std::cerr.flush();
  };
  for (std::size_t i = 0; i < done.size(); ++i) {
    workers[i % n].words.push_back("--run");
    workers[i % n].words.push_back(ids[done[i]]);
  }
  std::vector<std::string> pending(n);  // a line a worker has not finished writing
  std::vector<std::uintmax_t> read(n, 0);
  std::size_t next = 0;    // the first run not reported yet
  std::string unreadable;  // a line that is no run's verification: said once the workers are done
  const auto take_lines = [&] {
    if (!unreadable.empty()) return;
    for (std::size_t w = 0; w < n; ++w) {
      std::ifstream in(workers[w].stdout_path, std::ios::binary);
      if (!in) continue;
      in.seekg(static_cast<std::streamoff>(read[w]));
      std::string more((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      read[w] += more.size();
      pending[w] += more;
      for (std::size_t end; (end = pending[w].find('\n')) != std::string::npos;) {
        const std::string line = pending[w].substr(0, end);
        pending[w].erase(0, end + 1);
        // Thrown from here, the workers would be left unwaited for: kept, and said after.
        Verification v;
        try {
          v = verification_from_json(nlohmann::json::parse(line));
        } catch (const std::exception& e) {
          unreadable = "--jobs: a worker wrote a line that is not a run's verification (" +
                       std::string(e.what()) + "): " + line.substr(0, 200);
          return;
        }
        const auto at = std::find(ids.begin(), ids.end(), v.id);
        if (at == ids.end()) {
          unreadable = "--jobs: a worker reported run " + v.id + ", which is not one of these";
          return;
        }
        got[static_cast<std::size_t>(at - ids.begin())] = std::move(v);
      }
    }
    for (; next < runs.size() && got[next]; ++next) reporter.add(*got[next], runs[next]);
  };
  const WorkersEnded ended = n > 0 ? wait_workers(start_workers(workers), take_lines) : WorkersEnded{};
  take_lines();
  if (ended.stop_signal == 0) relay_errors();
  if (ended.stop_signal != 0 || next < runs.size()) {
    // Every run that was verified is reported, those after a gap too.
    for (std::size_t k = next; k < runs.size(); ++k)
      if (got[k]) reporter.add(*got[k], runs[k]);
    reporter.interrupted();
  }
  if (ended.stop_signal != 0) throw stopped(ended.stop_signal, "; the worker processes stopped");
  if (!unreadable.empty()) throw RunError(unreadable);
  if (next < runs.size()) {
    const std::size_t i = static_cast<std::size_t>(std::find(done.begin(), done.end(), next) - done.begin());
    const int status = i < done.size() ? ended.statuses[i % n] : -1;
    throw RunError("--jobs: the worker process given run " + ids[next] + " " + describe_end(status) +
                   " before it verified it" +
                   (WIFEXITED(status) && WEXITSTATUS(status) != 0 ? " (its message is above)" : "") +
                   "; the runs verified are reported above");
  }
  return reporter.finish(runs.size());
}

}  // namespace

int verify_command(const VerifyArgs& args, char** argv) {
  std::vector<Study> runs;
  std::vector<std::string> ids;
  std::vector<bool> matched(args.only.size(), false);
  for (Study& run : expand_study(args.path, args.overrides)) {
    std::string id = run_id(run.params);
    bool wanted = args.only.empty();
    for (std::size_t k = 0; k < args.only.size(); ++k) {
      if (id.rfind(args.only[k], 0) == 0) wanted = matched[k] = true;
    }
    if (!wanted) continue;
    runs.push_back(std::move(run));
    ids.push_back(std::move(id));
  }
  for (std::size_t k = 0; k < args.only.size(); ++k) {
    if (!matched[k]) {
      throw InputError("--run " + args.only[k] + ": no run of " + args.path +
                       " has an id that starts with it (`caldera run " + args.path +
                       " --dry-run` lists them)");
    }
  }
  if (!args.keep.empty()) {
    if (fs::exists(args.keep) && !fs::is_directory(args.keep))
      throw InputError("--keep " + args.keep + ": is a file; expected a folder for the reruns");
    for (const std::string& id : ids) {
      if (fs::exists(fs::path(args.keep) / id)) {
        throw InputError(
            "--keep " + args.keep + ": " + (fs::path(args.keep) / id).string() +
            " exists already; expected a folder that holds no rerun of these runs (remove it, or "
            "keep the reruns elsewhere)");
      }
    }
  }
  // Read only, an older schema upgraded in memory: not even a sync of what Slurm tasks finished
  // (`caldera sync` takes that in first). Everything is read before the first rerun and the
  // catalogue closed: another process may write it during the reruns' hours.
  std::vector<CataloguedRun> catalogued;
  {
    catalog::check_catalogue_exists(args.catalog);
    catalog::Catalog catalog(args.catalog, catalog::Access::read_only);
    for (const std::string& id : ids) catalogued.push_back(read_catalogued_run(catalog, id));
  }
  install_stop_handlers();  // (before, nothing was begun: a signal ends the process as it would any)
  if (!args.keep.empty()) {
    std::error_code ec;
    fs::create_directories(args.keep, ec);
    if (ec) throw RunError("--keep " + args.keep + ": cannot create the folder: " + ec.message());
  }
  if (args.format == "text") {
    std::printf("verify  %s: %zu run%s, catalogue %s", args.path.c_str(), runs.size(),
                runs.size() == 1 ? "" : "s", args.catalog.c_str());
    if (args.jobs > 1) std::printf(", up to %d at a time", args.jobs);
    std::printf("\n");
    std::fflush(stdout);
  }
  Reporter reporter(args);
  if (args.jobs > 1 && !args.worker) return verify_in_workers(args, argv, runs, ids, catalogued, reporter);

  std::optional<ScratchFolder> scratch;
  const fs::path root = args.keep.empty() ? scratch.emplace().path() : fs::path(args.keep);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const fs::path dir = root / ids[k];
    std::optional<TerminalProgress> progress;
    progress.emplace(args.progress && isatty(STDERR_FILENO) != 0);
    Verification v;
    try {
      v = verify_run(runs[k], catalogued[k], dir.string(), &*progress);
    } catch (const Interrupted&) {
      progress.reset();
      reporter.interrupted();
      throw;
    }
    progress->finish();
    progress.reset();
    if (args.keep.empty()) {
      std::error_code ec;
      fs::remove_all(dir, ec);  // a large run's results need not wait for the others'
      v.rerun_dir.clear();
    }
    reporter.add(v, runs[k]);
    // A stop signal that came while the comparison ran stops the verify here.
    if (const int sig = pending_stop_signal(); sig != 0 && k + 1 < runs.size()) {
      reporter.interrupted();
      throw stopped(sig, " after run " + ids[k]);
    }
  }
  return reporter.finish(runs.size());
}

}  // namespace caldera::cli
