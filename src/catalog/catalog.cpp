#include "catalog/catalog.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>

#include "catalog/paths.hpp"
#include "core/error.hpp"

namespace caldera::catalog {

const std::vector<Migration>& migrations() {
  // Generated at configure time from db/NNN_*.sql (CMakeLists.txt), in file-name order.
  static const std::vector<Migration> all = {
#include "caldera_migrations.inc"
  };
  return all;
}

bool is_count_metric(std::string_view name) {
  // The runs report these (stage/geostatic.cpp, stage/lowering.cpp, study/runner.cpp).
  static constexpr std::string_view counts[] = {"steps",           "geostatic.steps",    "lowering.steps",
                                                "particles",       "boundary_particles", "threads",
                                                "checkpoint.count"};
  return std::find(std::begin(counts), std::end(counts), name) != std::end(counts);
}

std::optional<std::int64_t> count_value(std::string_view name, double value) {
  if (!is_count_metric(name) || !std::isfinite(value) || std::abs(value) >= 9.0e15 ||
      value != std::trunc(value))
    return std::nullopt;
  return static_cast<std::int64_t>(value);
}

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

namespace {

/// SQL identifiers for the wide view's columns: the name in double quotes, quotes doubled.
std::string quote_identifier(const std::string& name) {
  std::string s = "\"";
  for (const char c : name) s += c == '"' ? std::string("\"\"") : std::string(1, c);
  return s + "\"";
}

std::string quote_literal(const std::string& text) {
  std::string s = "'";
  for (const char c : text) s += c == '\'' ? std::string("''") : std::string(1, c);
  return s + "'";
}

}  // namespace

// Seconds since an ISO 8601 UTC time written by utc_now; a huge number when unparsable.
double age_seconds(const std::string& iso) {
  std::tm tm{};
  int ms = 0;
  if (std::sscanf(iso.c_str(), "%d-%d-%dT%d:%d:%d.%dZ", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                  &tm.tm_min, &tm.tm_sec, &ms) < 6) {
    return 1e30;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  const std::time_t then = timegm(&tm);
  const auto now = std::chrono::system_clock::now();
  const double now_s = std::chrono::duration<double>(now.time_since_epoch()).count();
  return now_s - (static_cast<double>(then) + ms / 1000.0);
}

bool process_alive(std::int64_t pid) {
  if (pid <= 0) return false;
  return kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

std::string this_host() {
  char buf[256] = {};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

namespace {

/// Records `study` as one of the run's studies, inside the caller's write transaction.
void insert_member(Database& db, const std::string& id, const std::string& study) {
  Statement member = db.prepare("INSERT OR IGNORE INTO study_runs (study, run_id) VALUES (?1, ?2)");
  member.bind(1, study).bind(2, id).run();
}

/// A database with no caldera schema version is new to caldera; one that holds tables already is
/// another program's, and caldera must not write its own schema into it. One statement reads
/// both, so that another caldera creating the same catalogue at this moment is seen either
/// before (no tables) or after (a version).
void refuse_foreign(Database& db) {
  Statement q = db.prepare(
      "SELECT name FROM sqlite_schema WHERE type = 'table' AND name NOT LIKE 'sqlite%' "
      "AND (SELECT user_version FROM pragma_user_version) = 0 ORDER BY name LIMIT 4");
  std::vector<std::string> tables;
  while (q.step()) tables.push_back(q.text(0));
  if (tables.empty()) return;
  std::string list;
  for (std::size_t i = 0; i < tables.size() && i < 3; ++i) list += (i > 0 ? ", " : "") + tables[i];
  if (tables.size() > 3) list += ", ...";
  throw InputError(db.path() +
                   ": an SQLite database, but not a caldera catalogue: it holds tables of its own (" + list +
                   ") and no caldera schema version; give --catalog a new file or an existing catalogue");
}

}  // namespace

Catalog::Catalog(const std::string& path, Access access)
    : db_(checked_path(path, access), refuse_foreign, access) {
  migrate();
}

Catalog Catalog::open_existing(const std::string& path) {
  check_catalogue_exists(path);
  return Catalog(path);
}

Catalog Catalog::open_to_read(const std::string& path) {
  check_catalogue_exists(path);
  return Catalog(path, unwritable(path).empty() ? Access::read_write : Access::read_only);
}

int Catalog::schema_version() {
  Statement q = db_.prepare("PRAGMA user_version");
  q.step();
  return static_cast<int>(q.integer(0));
}

void Catalog::migrate() {
  const auto& all = migrations();
  const int latest = static_cast<int>(all.size());
  if (schema_version() > latest) {
    throw RunError(db_.path() + ": the catalogue's schema is version " + std::to_string(schema_version()) +
                   ", newer than this build's " + std::to_string(latest) + "; use a newer caldera");
  }
  if (db_.read_only()) {
    if (schema_version() == latest) return;
    // An older catalogue that may not be written (an archive, another user's) is upgraded in a
    // copy in memory, which is then made to refuse writes as the file would.
    db_.copy_into_memory();
    upgrade(latest);
    db_.exec("PRAGMA query_only = 1");
    return;
  }
  upgrade(latest);
}

void Catalog::upgrade(int latest) {
  const auto& all = migrations();
  while (true) {
    bool applied = false;
    db_.write([&] {
      const int v = schema_version();  // re-read under the write lock: another process may have migrated
      if (v >= latest) return;
      db_.exec(all[static_cast<std::size_t>(v)].sql);
      db_.exec("PRAGMA user_version = " + std::to_string(v + 1));
      // A migration may drop run_table (db/008_study_views.sql): the last one builds it again,
      // with today's columns, in its own transaction, so that no reader ever finds it missing.
      if (v + 1 == latest) refresh_wide_view();
      applied = true;
    });
    if (!applied) break;
  }
}

bool Catalog::add_run(const NewRun& run) {
  bool added = false;
  db_.write([&] {
    Statement ins = db_.prepare(
        "INSERT INTO runs (id, study, study_file, run_dir, created_at) VALUES (?1, ?2, ?3, ?4, ?5) "
        "ON CONFLICT (id) DO NOTHING");
    ins.bind(1, run.id).bind(2, run.study).bind(3, run.study_file).bind(4, run.run_dir).bind(5, utc_now());
    ins.run();
    added = db_.changes() > 0;
    // The study is one of the run's, whether it catalogued the run or another study did first
    // (a new run's first study is also recorded by the trigger of db/007_study_runs.sql).
    insert_member(db_, run.id, run.study);
    if (!added) return;
    Statement p = db_.prepare("INSERT INTO parameters (run_id, key, value, kind) VALUES (?1, ?2, ?3, ?4)");
    Statement n = db_.prepare("INSERT OR IGNORE INTO names (what, name) VALUES ('parameter', ?1)");
    for (const ParameterRow& row : run.parameters) {
      p.bind(1, run.id).bind(2, row.key).bind(3, row.value).bind(4, row.kind);
      p.run();
      p.reset();
      n.bind(1, row.key).run();
      n.reset();
    }
  });
  return added;
}

Claim Catalog::claim(const std::string& id, const Provenance& who, double stale_seconds,
                     const std::string& failed_since) {
  Claim result = Claim::running_elsewhere;
  db_.write([&] {
    Statement q = db_.prepare("SELECT status, heartbeat_at, host, pid, ended_at FROM runs WHERE id = ?1");
    q.bind(1, id);
    if (!q.step()) throw RunError(db_.path() + ": catalogue: no run " + id);
    const std::string status = q.text(0);
    if (status == "done") {
      result = Claim::done;
      return;
    }
    // utc_now's times have a fixed width, so they compare as text.
    if (status == "failed" && !failed_since.empty() && q.text(4) >= failed_since) {
      result = Claim::failed_since;
      return;
    }
    if (status == "running") {
      const bool same_host = q.text(2) == this_host();
      const bool dead = same_host && !process_alive(q.integer(3));
      if (!dead && age_seconds(q.text(1)) < stale_seconds) return;  // alive elsewhere
    }
    Statement u = db_.prepare(
        "UPDATE runs SET status = 'running', attempts = attempts + 1, started_at = ?2, heartbeat_at = ?2, "
        "ended_at = NULL, error = NULL, host = ?3, pid = ?4, threads = ?5, stage = NULL, delta = NULL, "
        "fraction = NULL, git_commit = ?6, git_dirty = ?7, build_type = ?8, compiler = ?9, libraries = ?10, "
        "code_version = ?11 WHERE id = ?1");
    const std::string now = utc_now();
    u.bind(1, id).bind(2, now).bind(3, who.host.empty() ? this_host() : who.host).bind(4, who.pid);
    u.bind(5, who.threads)
        .bind(6, who.git_commit)
        .bind(7, std::int64_t{who.git_dirty})
        .bind(8, who.build_type);
    u.bind(9, who.compiler).bind(10, who.libraries).bind(11, who.code_version);
    u.run();
    // A run taken over starts afresh: whatever the dead attempt recorded is gone.
    for (const char* table : {"metrics", "load_curve"}) {
      Statement d = db_.prepare(std::string("DELETE FROM ") + table + " WHERE run_id = ?1");
      d.bind(1, id).run();
    }
    result = Claim::claimed;
  });
  return result;
}

void Catalog::heartbeat(const std::string& id, const std::string& stage, double delta, double fraction) {
  db_.write([&] {
    Statement u = db_.prepare(
        "UPDATE runs SET heartbeat_at = ?2, stage = ?3, delta = ?4, fraction = ?5 WHERE id = ?1 AND status = "
        "'running'");
    u.bind(1, id).bind(2, utc_now()).bind(3, stage).bind(4, delta);
    u.bind(5, fraction >= 0.0 ? Value{fraction} : Value{});
    u.run();
  });
}

void Catalog::write_results(const std::string& id, const std::vector<MetricRow>& metrics,
                            const std::vector<LoadRow>& curve) {
  for (const char* table : {"metrics", "load_curve"}) {
    Statement d = db_.prepare(std::string("DELETE FROM ") + table + " WHERE run_id = ?1");
    d.bind(1, id).run();
  }
  Statement m = db_.prepare("INSERT INTO metrics (run_id, name, value, unit, position) VALUES (?1, ?2, ?3, ?4, ?5)");
  Statement n = db_.prepare("INSERT OR IGNORE INTO names (what, name) VALUES ('metric', ?1)");
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    const MetricRow& row = metrics[k];
    n.bind(1, row.name).run();
    n.reset();
    m.bind(1, id).bind(2, row.name).bind(3, row.value).bind(4, row.unit).bind(5, static_cast<std::int64_t>(k));
    m.run();
    m.reset();
  }
  Statement c = db_.prepare(
      "INSERT INTO load_curve (run_id, sample, delta, fy, kinetic, work_trapdoor, work_gravity, time, step, "
      "work_viscous) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)");
  for (std::size_t k = 0; k < curve.size(); ++k) {
    const LoadRow& r = curve[k];
    c.bind(1, id).bind(2, static_cast<std::int64_t>(k)).bind(3, r.delta).bind(4, r.fy).bind(5, r.kinetic);
    c.bind(6, r.work_trapdoor).bind(7, r.work_gravity).bind(8, r.time).bind(9, r.step);
    if (std::isnan(r.work_viscous))
      c.bind(10, Value{});
    else
      c.bind(10, r.work_viscous);
    c.run();
    c.reset();
  }
  refresh_wide_view();
}

void Catalog::finish(const std::string& id, const std::string& results_file,
                     const std::vector<MetricRow>& metrics, const std::vector<LoadRow>& curve) {
  db_.write([&] {
    write_results(id, metrics, curve);
    // The progress columns end where the run did: all of it, at the last sample's delta, in no
    // stage (the last heartbeat's may be seconds old).
    Statement u = db_.prepare(
        "UPDATE runs SET status = 'done', results_file = ?2, ended_at = ?3, heartbeat_at = ?3, error = NULL, "
        "stage = NULL, fraction = 1.0, delta = ?4 WHERE id = ?1");
    u.bind(1, id).bind(2, results_file).bind(3, utc_now());
    if (curve.empty()) {
      u.bind(4, Value{});
    } else {
      u.bind(4, curve.back().delta);
    }
    u.run();
  });
}

bool Catalog::ingest(const RunRecord& r, const std::string& digest) {
  bool changed = false;
  db_.write([&] {
    Statement q = db_.prepare("SELECT state_digest, status FROM runs WHERE id = ?1");
    q.bind(1, r.id);
    if (!q.step()) throw RunError(db_.path() + ": catalogue: no run " + r.id + " to take a record of");
    if (q.text(0) == digest || q.text(1) == "done") return;
    const bool done = r.status == "done";
    Statement u = db_.prepare(
        "UPDATE runs SET status = ?2, error = ?3, attempts = ?4, started_at = ?5, ended_at = ?6, heartbeat_at = ?7, "
        "host = ?8, pid = ?9, threads = ?10, stage = ?11, delta = ?12, fraction = ?13, git_commit = ?14, "
        "git_dirty = ?15, build_type = ?16, compiler = ?17, libraries = ?18, code_version = ?19, slurm_job = ?20, "
        "slurm_task = ?21, slurm_restarts = ?22, state_sequence = ?23, results_file = ?24, state_digest = ?25 WHERE id = ?1");
    const auto text_or_null = [](const std::string& t) { return t.empty() ? Value{} : Value{t}; };
    u.bind(1, r.id).bind(2, r.status).bind(3, text_or_null(r.error)).bind(4, r.attempts);
    u.bind(5, text_or_null(r.started_at)).bind(6, text_or_null(r.ended_at)).bind(7, text_or_null(r.heartbeat_at));
    u.bind(8, r.who.host).bind(9, r.who.pid).bind(10, r.who.threads);
    if (done) {  // as finish() leaves them
      u.bind(11, Value{}).bind(12, r.curve.empty() ? Value{} : Value{r.curve.back().delta}).bind(13, 1.0);
    } else {
      u.bind(11, text_or_null(r.stage))
          .bind(12, r.delta)
          .bind(13, r.fraction >= 0.0 ? Value{r.fraction} : Value{});
    }
    u.bind(14, r.who.git_commit).bind(15, std::int64_t{r.who.git_dirty}).bind(16, r.who.build_type);
    u.bind(17, r.who.compiler).bind(18, r.who.libraries).bind(19, r.who.code_version);
    u.bind(20, text_or_null(r.slurm_job)).bind(21, r.slurm_task >= 0 ? Value{r.slurm_task} : Value{});
    u.bind(22, r.slurm_restarts).bind(23, r.sequence).bind(24, done ? text_or_null(r.results_file) : Value{});
    u.bind(25, digest);
    u.run();
    Statement d = db_.prepare("DELETE FROM checkpoints WHERE run_id = ?1");
    d.bind(1, r.id).run();
    Statement c = db_.prepare("INSERT INTO checkpoints (run_id, path, step, sha256, created_at) VALUES (?1, ?2, ?3, ?4, ?5)");
    for (const CheckpointRow& k : r.checkpoints) {
      c.bind(1, r.id).bind(2, k.path).bind(3, k.step).bind(4, k.sha256).bind(5, k.created_at);
      c.run();
      c.reset();
    }
    write_results(r.id, done ? r.metrics : std::vector<MetricRow>{}, done ? r.curve : std::vector<LoadRow>{});
    changed = true;
  });
  return changed;
}

void Catalog::set_slurm(const std::string& id, const std::string& job, std::int64_t task, const std::string& run_dir) {
  db_.write([&] {
    Statement u = db_.prepare("UPDATE runs SET slurm_job = ?2, slurm_task = ?3, run_dir = ?4 WHERE id = ?1");
    u.bind(1, id).bind(2, job).bind(3, task).bind(4, run_dir);
    u.run();
  });
}

void Catalog::record_checkpoint(const std::string& id, const std::string& path, std::int64_t step,
                                const std::string& sha256, const std::vector<std::string>& removed) {
  db_.write([&] {
    Statement u = db_.prepare(
        "INSERT INTO checkpoints (run_id, path, step, sha256, created_at) VALUES (?1, ?2, ?3, ?4, ?5) "
        "ON CONFLICT (run_id, path) DO UPDATE SET step = excluded.step, sha256 = excluded.sha256, "
        "created_at = excluded.created_at");
    u.bind(1, id).bind(2, path).bind(3, step).bind(4, sha256).bind(5, utc_now());
    u.run();
    for (const std::string& r : removed) {
      Statement d = db_.prepare("DELETE FROM checkpoints WHERE run_id = ?1 AND path = ?2");
      d.bind(1, id).bind(2, r).run();
    }
  });
}

void Catalog::forget_checkpoints(const std::string& id) {
  db_.write([&] {
    Statement d = db_.prepare("DELETE FROM checkpoints WHERE run_id = ?1");
    d.bind(1, id).run();
  });
}

void Catalog::move_run_dir(const std::string& id, const std::string& to) {
  db_.write([&] {
    Statement q = db_.prepare("SELECT run_dir FROM runs WHERE id = ?1");
    q.bind(1, id);
    if (!q.step() || q.is_null(0)) return;
    std::string from = q.text(0);
    while (from.size() > 1 && from.back() == '/') from.pop_back();  // `--output out/` records "out/"
    if (!from.empty()) {
      // A path under the old directory: it, a slash, and the rest.
      Statement u = db_.prepare(
          "UPDATE checkpoints SET path = ?3 || substr(path, length(?2) + 1) "
          "WHERE run_id = ?1 AND substr(path, 1, length(?2) + 1) = ?2 || '/'");
      u.bind(1, id).bind(2, from).bind(3, to).run();
    }
    Statement r = db_.prepare("UPDATE runs SET run_dir = ?2 WHERE id = ?1");
    r.bind(1, id).bind(2, to).run();
  });
}

void Catalog::stop(const std::string& id, const std::string& status, const std::string& error) {
  db_.write([&] {
    Statement u = db_.prepare("UPDATE runs SET status = ?2, error = ?3, ended_at = ?4 WHERE id = ?1");
    u.bind(1, id).bind(2, status).bind(3, error).bind(4, utc_now());
    u.run();
  });
}

bool Catalog::withdraw(const std::string& id) {
  bool removed = false;
  db_.write([&] {
    Statement d = db_.prepare(
        "DELETE FROM runs WHERE id = ?1 AND status = 'pending' AND attempts = 0 AND slurm_job IS NULL");
    d.bind(1, id).run();
    removed = db_.changes() > 0;
  });
  return removed;
}

void Catalog::refresh_wide_view() {
  // run_table: one row per run, one column per parameter and per metric name in the catalogue.
  // SQLite has no pivot, so the view is rebuilt (inside the caller's transaction) when a name
  // appears that it lacks.
  std::vector<std::string> params, metrics;
  {
    Statement q = db_.prepare("SELECT name FROM names WHERE what = 'parameter' ORDER BY name");
    while (q.step()) params.push_back(q.text(0));
    Statement m = db_.prepare("SELECT name FROM names WHERE what = 'metric' ORDER BY name");
    while (m.step()) metrics.push_back(m.text(0));
  }
  // The signature names the view's layout as well as its columns, so that a catalogue whose view
  // predates the `studies` column (schema 8) gets it too.
  std::string signature = "layout 2\n";
  for (const auto& p : params) signature += "p:" + p + "\n";
  for (const auto& m : metrics) signature += "m:" + m + "\n";
  {
    Statement q = db_.prepare("SELECT sql FROM sqlite_schema WHERE type = 'view' AND name = 'run_table'");
    if (q.step() && q.text(0).find("/*" + std::to_string(std::hash<std::string>{}(signature)) + "*/") !=
                        std::string::npos) {
      return;
    }
  }
  std::string sql = "CREATE VIEW run_table AS /*" + std::to_string(std::hash<std::string>{}(signature)) +
                    "*/ SELECT r.id, r.study, (SELECT group_concat(study, ',') FROM (SELECT study FROM "
                    "study_runs WHERE run_id = r.id ORDER BY study)) AS studies, r.status";
  std::set<std::string> used = {"id", "study", "studies", "status"};
  const auto column = [&](const std::string& name, const char* table, const char* key) {
    std::string label = name;
    if (!used.insert(label).second)
      label = std::string(table) + "." + name;  // a metric named like a parameter
    used.insert(label);
    sql += ", (SELECT value FROM " + std::string(table) + " WHERE run_id = r.id AND " + key + " = " +
           quote_literal(name) + ") AS " + quote_identifier(label);
  };
  for (const auto& p : params) column(p, "parameters", "key");
  for (const auto& m : metrics) column(m, "metrics", "name");
  sql += ", r.results_file, r.started_at, r.ended_at FROM runs r";
  db_.exec("DROP VIEW IF EXISTS run_table");
  db_.exec(sql);
}

void Catalog::add_to_study(const std::string& id, const std::string& study) {
  db_.write([&] { insert_member(db_, id, study); });
}

}  // namespace caldera::catalog
