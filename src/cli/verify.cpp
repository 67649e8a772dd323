// `caldera verify STUDY`: each done run of the study executed again in a folder of its own and
// compared with what the catalogue and its results file hold.

#include "cli/verify.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <system_error>

#include "catalog/catalog.hpp"
#include "catalog/paths.hpp"
#include "cli/progress.hpp"
#include "cli/report.hpp"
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
  return out;
}

}  // namespace

int verify_command(const VerifyArgs& args) {
  install_stop_handlers();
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
  std::optional<ScratchFolder> scratch;
  fs::path root;
  if (args.keep.empty()) {
    scratch.emplace();
    root = scratch->path();
  } else {
    std::error_code ec;
    fs::create_directories(args.keep, ec);
    if (ec) throw RunError("--keep " + args.keep + ": cannot create the folder: " + ec.message());
    root = args.keep;
  }

  if (args.format == "text") {
    std::printf("verify  %s: %zu run%s, catalogue %s\n", args.path.c_str(), runs.size(),
                runs.size() == 1 ? "" : "s", args.catalog.c_str());
    std::fflush(stdout);
  }
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  std::size_t identical = 0, differs = 0, failed = 0, not_done = 0;
  try {
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const fs::path dir = root / ids[k];
      std::optional<TerminalProgress> progress;
      progress.emplace(args.progress && isatty(STDERR_FILENO) != 0);
      Verification v = verify_run(runs[k], catalogued[k], dir.string(), &*progress);
      progress->finish();
      progress.reset();
      if (args.keep.empty()) {
        std::error_code ec;
        fs::remove_all(dir, ec);  // a large run's results need not wait for the others'
        v.rerun_dir.clear();
      }
      switch (v.verdict) {
        case Verdict::identical:
          ++identical;
          break;
        case Verdict::differs:
          ++differs;
          break;
        case Verdict::failed:
          ++failed;
          break;
        case Verdict::not_done:
          ++not_done;
          break;
      }
      if (args.format == "json") {
        all.push_back(verification_json(v, runs[k]));
      } else {
        std::printf("\n");
        print_verification(v, runs[k]);
        std::fflush(stdout);
      }
      // A stop signal that came while the comparison ran stops the verify here.
      if (const int sig = pending_stop_signal(); sig != 0 && k + 1 < runs.size())
        throw Interrupted(sig, std::string("interrupted by ") + signal_name(sig) + " after run " + ids[k]);
    }
  } catch (const Interrupted&) {
    if (args.format == "json") std::cout << all.dump(2) << '\n';  // what was verified before
    throw;
  }
  if (args.format == "json") {
    std::cout << all.dump(2) << '\n';
  } else {
    std::printf("\nverify  %zu run%s: %zu identical, %zu differing, %zu failed now, %zu not done\n",
                runs.size(), runs.size() == 1 ? "" : "s", identical, differs, failed, not_done);
  }
  if (differs + failed > 0) {
    const std::size_t done = identical + differs + failed;
    throw RunError(std::to_string(differs) + " of the " + std::to_string(done) + " done runs " +
                   (differs == 1 ? "differs" : "differ") + " from the catalogue and " +
                   std::to_string(failed) + " failed now" +
                   (failed > 0 ? " (each one's error is above)" : ""));
  }
  if (identical == 0) {
    throw RunError("none of the " + std::to_string(runs.size()) + " runs of " + args.path + " is done in " +
                   args.catalog + "; nothing was verified");
  }
  return 0;
}

}  // namespace caldera::cli
