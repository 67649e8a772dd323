#include "study/run_state.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "io/files.hpp"
#include "io/hdf5.hpp"

namespace caldera {
namespace {

using nlohmann::json;
constexpr int kFormat = 1;

/// JSON has no NaN or infinity: they are written as null and read back as NaN.
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
double number(const json& j) { return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>(); }

/// A results path as the record keeps it: relative to the run directory when it lies inside.
std::string relative_to(const std::string& dir, const std::string& path) {
  if (path.empty()) return path;
  const std::filesystem::path rel = std::filesystem::path(path).lexically_relative(dir);
  return rel.empty() || rel.native().rfind("..", 0) == 0 ? path : rel.string();
}

}  // namespace

std::string run_state_path(const std::string& run_dir) { return (std::filesystem::path(run_dir) / "state.json").string(); }

void write_run_state(const std::string& run_dir, RunState& state) {
  catalog::RunRecord& r = state.record;
  ++r.sequence;
  json j;
  j["format"] = kFormat;
  j["id"] = r.id;
  j["study"] = state.study;
  j["study_file"] = state.study_file;
  j["status"] = r.status;
  j["sequence"] = r.sequence;
  j["attempts"] = r.attempts;
  j["error"] = r.error;
  j["started_at"] = r.started_at;
  j["ended_at"] = r.ended_at;
  j["heartbeat_at"] = r.heartbeat_at;
  j["stage"] = r.stage;
  j["delta"] = number(r.delta);
  j["fraction"] = number(r.fraction);
  j["slurm"] = {{"job", r.slurm_job}, {"task", r.slurm_task}, {"restarts", r.slurm_restarts}};
  const catalog::Provenance& w = r.who;
  j["provenance"] = {{"host", w.host},           {"pid", w.pid},           {"threads", w.threads},
                     {"git_commit", w.git_commit}, {"git_dirty", w.git_dirty}, {"build_type", w.build_type},
                     {"compiler", w.compiler},   {"libraries", w.libraries}, {"code_version", w.code_version}};
  j["checkpoints"] = json::array();
  for (const catalog::CheckpointRow& c : r.checkpoints) {
    j["checkpoints"].push_back({{"path", c.path}, {"step", c.step}, {"sha256", c.sha256}, {"created_at", c.created_at}});
  }
  j["results_file"] = relative_to(run_dir, r.results_file);
  j["results_sha256"] = state.results_sha256;
  j["metrics"] = json::array();
  for (const catalog::MetricRow& m : r.metrics) j["metrics"].push_back({m.name, number(m.value), m.unit});
  j["load_curve"] = json::array();
  for (const catalog::LoadRow& s : r.curve) {
    j["load_curve"].push_back({number(s.delta), number(s.fy), number(s.kinetic), number(s.work_trapdoor),
                               number(s.work_gravity), number(s.time), s.step, number(s.work_viscous)});
  }
  io::write_file_durably(run_state_path(run_dir), j.dump(1) + "\n");
}

std::optional<RunState> read_run_state(const std::string& run_dir) {
  const std::string path = run_state_path(run_dir);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RunError(path + ": cannot read the run's state");
  std::ostringstream text;
  text << in.rdbuf();
  RunState s;
  s.digest = io::bytes_sha256(text.str().data(), text.str().size());
  try {
    const json j = json::parse(text.str());
    if (j.at("format").get<int>() != kFormat) {
      throw RunError(path + ": a run state of format " + std::to_string(j.at("format").get<int>()) +
                     "; this build reads format " + std::to_string(kFormat));
    }
    catalog::RunRecord& r = s.record;
    r.id = j.at("id").get<std::string>();
    s.study = j.at("study").get<std::string>();
    s.study_file = j.at("study_file").get<std::string>();
    r.status = j.at("status").get<std::string>();
    if (r.status != "running" && r.status != "interrupted" && r.status != "failed" && r.status != "done")
      throw RunError(path + ": status: expected running, interrupted, failed or done, got '" + r.status + "'");
    r.sequence = j.at("sequence").get<std::int64_t>();
    r.attempts = j.at("attempts").get<std::int64_t>();
    r.error = j.at("error").get<std::string>();
    r.started_at = j.at("started_at").get<std::string>();
    r.ended_at = j.at("ended_at").get<std::string>();
    r.heartbeat_at = j.at("heartbeat_at").get<std::string>();
    r.stage = j.at("stage").get<std::string>();
    r.delta = number(j.at("delta"));
    r.fraction = number(j.at("fraction"));
    const json& slurm = j.at("slurm");
    r.slurm_job = slurm.at("job").get<std::string>();
    r.slurm_task = slurm.at("task").get<std::int64_t>();
    r.slurm_restarts = slurm.at("restarts").get<std::int64_t>();
    const json& p = j.at("provenance");
    r.who.host = p.at("host").get<std::string>();
    r.who.pid = p.at("pid").get<std::int64_t>();
    r.who.threads = p.at("threads").get<std::int64_t>();
    r.who.git_commit = p.at("git_commit").get<std::string>();
    r.who.git_dirty = p.at("git_dirty").get<bool>();
    r.who.build_type = p.at("build_type").get<std::string>();
    r.who.compiler = p.at("compiler").get<std::string>();
    r.who.libraries = p.at("libraries").get<std::string>();
    r.who.code_version = p.at("code_version").get<std::string>();
    for (const json& c : j.at("checkpoints")) {
      r.checkpoints.push_back({c.at("path").get<std::string>(), c.at("step").get<std::int64_t>(),
                               c.at("sha256").get<std::string>(), c.at("created_at").get<std::string>()});
    }
    const std::string results = j.at("results_file").get<std::string>();
    r.results_file = results.empty() || std::filesystem::path(results).is_absolute()
                         ? results
                         : (std::filesystem::path(run_dir) / results).string();
    s.results_sha256 = j.at("results_sha256").get<std::string>();
    for (const json& m : j.at("metrics")) r.metrics.push_back({m.at(0).get<std::string>(), number(m.at(1)), m.at(2).get<std::string>()});
    for (const json& c : j.at("load_curve")) {
      // A record written before the viscous work existed has seven entries a sample.
      r.curve.push_back({number(c.at(0)), number(c.at(1)), number(c.at(2)), number(c.at(3)), number(c.at(4)),
                         number(c.at(5)), c.at(6).get<std::int64_t>(),
                         c.size() > 7 ? number(c.at(7)) : std::numeric_limits<double>::quiet_NaN()});
    }
  } catch (const json::exception& e) {
    throw RunError(path + ": not a readable run state (" + e.what() + ")");
  }
  return s;
}

std::string done_record_problem(const RunState& state) {
  const std::string& file = state.record.results_file;
  if (file.empty()) return "the record names no results file";
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return file + " is missing";
  try {
    io::quiet_hdf5_errors();
    const io::Handle f = io::open_file_read(file);
    const std::string status = io::read_string_attribute(f.get(), "status", file);
    if (status != "done") return file + " is marked " + status + ", not done";
    if (io::file_sha256(file) != state.results_sha256) return file + " does not have the SHA-256 its record names";
  } catch (const RunError& e) {
    return e.what();
  }
  return "";
}

}  // namespace caldera
