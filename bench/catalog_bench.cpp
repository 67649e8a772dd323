// The catalogue's query speed: a query with two parameter conditions over a catalogue of
// 100,000 synthetic runs with 20 parameters each (issue 4's target: under 50 ms).
//   build/caldera_catalog_bench --benchmark_repetitions=5

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "catalog/catalog.hpp"
#include "catalog/select.hpp"

namespace {

namespace fs = std::filesystem;
using caldera::catalog::Catalog;
using caldera::catalog::Statement;

constexpr int kRuns = 100000;
constexpr int kParams = 20;

/// Builds (once) a catalogue of kRuns runs: psi0 in 0..45 by 5, H in {0.1, ..., 0.4}, and 18
/// other real parameters, plus a theta metric each.
Catalog& synthetic() {
  static std::unique_ptr<Catalog> catalog;
  if (catalog) return *catalog;
  const fs::path path = fs::temp_directory_path() / "caldera_catalog_bench.db";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
  catalog = std::make_unique<Catalog>(path.string());
  const auto start = std::chrono::steady_clock::now();
  catalog->db().write([&] {
    Statement run = catalog->db().prepare(
        "INSERT INTO runs (id, study, study_file, run_dir, created_at, status) VALUES (?1, 'bench', "
        "'b.toml', "
        "'runs', '2026-01-01T00:00:00.000Z', 'done')");
    Statement par = catalog->db().prepare(
        "INSERT INTO parameters (run_id, key, value, kind) VALUES (?1, ?2, ?3, 'real')");
    Statement met =
        catalog->db().prepare("INSERT INTO metrics (run_id, name, value) VALUES (?1, 'theta', ?2)");
    for (int r = 0; r < kRuns; ++r) {
      char id[32];
      std::snprintf(id, sizeof id, "%016x", r);
      run.bind(1, std::string(id));
      run.run();
      run.reset();
      const double psi = 5.0 * (r % 10), H = 0.1 * (1 + (r / 10) % 4);
      for (int k = 0; k < kParams; ++k) {
        const std::string key = k == 0   ? "material.psi0"
                                : k == 1 ? "scene.H"
                                         : "synthetic.p" + std::to_string(k);
        const double value = k == 0 ? psi : k == 1 ? H : static_cast<double>((r * 7 + k) % 1000);
        par.bind(1, std::string(id)).bind(2, key).bind(3, value);
        par.run();
        par.reset();
      }
      met.bind(1, std::string(id)).bind(2, psi + H);
      met.run();
      met.reset();
    }
    catalog->db().exec(
        "INSERT OR IGNORE INTO names (what, name) SELECT DISTINCT 'parameter', key FROM parameters");
    catalog->db().exec("INSERT OR IGNORE INTO names (what, name) VALUES ('metric', 'theta')");
  });
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "built %d runs x %d parameters in %.1f s (%.0f MB)\n", kRuns, kParams, s,
               static_cast<double>(fs::file_size(path)) / 1e6);
  return *catalog;
}

void BM_QueryTwoParameters(benchmark::State& state) {
  Catalog& c = synthetic();
  std::size_t rows = 0;
  for (auto _ : state) {
    const auto t = caldera::catalog::select_runs(c.db(), "psi0 = 30 and H = 0.2", {"theta"}, {});
    rows = t.rows.size();
    benchmark::DoNotOptimize(rows);
  }
  state.counters["rows"] = static_cast<double>(rows);  // 100000 / 40 = 2500
}
BENCHMARK(BM_QueryTwoParameters)->Unit(benchmark::kMillisecond);

/// The same query with both parameters declared with a default, as the command line declares
/// them: scene.H's default 0.2 meets "H = 0.2", so each run without the row would match too
/// (every run here has it), and the query checks for such runs.
void BM_QueryTwoParametersWithDefaults(benchmark::State& state) {
  Catalog& c = synthetic();
  caldera::catalog::Declared declared;
  declared.keys = {"material.psi0", "scene.H"};
  declared.defaults = {{"material.psi0", 0.0}, {"scene.H", 0.2}};
  std::size_t rows = 0;
  for (auto _ : state) {
    const auto t = caldera::catalog::select_runs(c.db(), "psi0 = 30 and H = 0.2", {"theta"}, declared);
    rows = t.rows.size();
    benchmark::DoNotOptimize(rows);
  }
  state.counters["rows"] = static_cast<double>(rows);  // 2500, as above
}
BENCHMARK(BM_QueryTwoParametersWithDefaults)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
