// The results file of a short run: its layout, units, snapshot fields and XDMF sidecar, read
// back through the HDF5 C API; and a failed run's file, which keeps what it wrote.

#include "io/results.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "study/runner.hpp"
#include "support/small_box.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;

Study short_study() {
  Study s;
  s.name = "short";
  s.path = "(test)";
  const ParamOrigin o{"test", 0};
  testing::set_small_box(s.params);
  s.params.set("stages.lowering.delta_max", 0.001, o);
  s.params.set("output.snapshots", RealList{0.0005}, o);
  return s;
}

class ResultsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / (std::string("caldera_results_") +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::string units_of(hid_t group, const std::string& name, const std::string& file) {
  const io::Handle set(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.valid()) return "(no dataset)";
  if (H5Aexists(set.get(), "units") <= 0) return "";
  return io::read_string_attribute(set.get(), "units", file);
}

TEST_F(ResultsTest, ADoneRunHoldsTheCurveMetricsAndSnapshots) {
  RunOptions options;
  options.results_dir = dir_.string();
  const RunResult r = run_study(short_study(), options);
  const std::string h5 = (dir_ / "results.h5").string();
  ASSERT_EQ(r.results_file, h5);

  const io::Handle f = io::open_file_read(h5);
  EXPECT_EQ(io::read_string_attribute(f.get(), "format", h5), "caldera-results");
  EXPECT_EQ(io::read_string_attribute(f.get(), "status", h5), "done");
  EXPECT_EQ(io::read_string_attribute(f.get(), "study", h5), "short");
  EXPECT_EQ(io::read_string_attribute(f.get(), "kinds", h5),
            "0 soil; 1 left wall; 2 right wall; 3 base; 4 trapdoor; 5 left slot wall; 6 right slot wall");
  {
    const io::Handle prm = io::open_group(f.get(), "parameters", h5);
    EXPECT_EQ(io::read_double_attribute(prm.get(), "scene.dx", h5), 0.005);
    EXPECT_EQ(io::read_string_attribute(prm.get(), "material.model", h5), "drucker-prager");
    EXPECT_EQ(io::read_string_attribute(prm.get(), "output.snapshots", h5), "[5e-04]");
  }
  {
    const io::Handle curve = io::open_group(f.get(), "load_curve", h5);
    const std::vector<double> delta = io::read_doubles(curve.get(), "delta", h5);
    const std::vector<double> fy = io::read_doubles(curve.get(), "fy", h5);
    ASSERT_EQ(delta.size(), r.curve.samples.size());
    for (std::size_t k = 0; k < delta.size(); ++k) {
      EXPECT_EQ(delta[k], r.curve.samples[k].delta);
      EXPECT_EQ(fy[k], r.curve.samples[k].fy);
    }
    EXPECT_EQ(units_of(curve.get(), "fy", h5), "N/m");
    EXPECT_EQ(units_of(curve.get(), "delta", h5), "m");
  }
  {
    const io::Handle metrics = io::open_group(f.get(), "metrics", h5);
    for (const stage::Metric& m : r.metrics.all()) {
      const std::vector<double> v = io::read_doubles(metrics.get(), m.name, h5);
      ASSERT_EQ(v.size(), 1u) << m.name;
      EXPECT_EQ(v[0], m.value) << m.name;
      EXPECT_EQ(units_of(metrics.get(), m.name, h5), m.unit) << m.name;
    }
  }
  // Two snapshots: delta = 0.5 mm and the final state.
  for (const char* key : {"snapshots/0000", "snapshots/0001"}) {
    SCOPED_TRACE(key);
    const io::Handle g = io::open_group(f.get(), key, h5);
    const std::vector<double> x = io::read_doubles(g.get(), "x", h5);
    EXPECT_GT(x.size(), 0u);
    for (const char* field : {"y",     "z",     "vx",           "vy",       "sxx",
                              "syy",   "szz",   "sxy",          "rho",      "exx",
                              "eyy",   "exy",   "shear_strain", "omega_xy", "viscous_dissipation",
                              "ep_xx", "ep_yy", "ep_zz",        "ep_xy",    "ep_acc",
                              "phi",   "psi",   "alpha_phi",    "k_c",      "alpha_psi"}) {
      EXPECT_EQ(io::read_doubles(g.get(), field, h5).size(), x.size()) << field;
    }
    EXPECT_EQ(units_of(g.get(), "sxx", h5), "Pa");
    EXPECT_EQ(units_of(g.get(), "phi", h5), "degrees");
    EXPECT_EQ(units_of(g.get(), "k_c", h5), "Pa");
    EXPECT_EQ(units_of(g.get(), "omega_xy", h5), "1/s");
    EXPECT_EQ(units_of(g.get(), "viscous_dissipation", h5), "W/m^3");
    EXPECT_TRUE(io::has_link(g.get(), "kind"));
    EXPECT_TRUE(io::has_link(g.get(), "id"));
    EXPECT_GT(io::read_double_attribute(g.get(), "delta", h5), 0.0);
    EXPECT_TRUE(std::isfinite(io::read_double_attribute(g.get(), "theta", h5)));
  }
  EXPECT_EQ(io::read_double_attribute(io::open_group(f.get(), "snapshots/0001", h5).get(), "theta", h5),
            r.metrics.at("theta"));

  // The sidecar names both snapshots and only datasets that exist.
  std::ifstream in(dir_ / "results.xdmf");
  std::stringstream text;
  text << in.rdbuf();
  const std::string xdmf = text.str();
  EXPECT_NE(xdmf.find("CollectionType=\"Temporal\""), std::string::npos);
  std::size_t items = 0;
  for (std::size_t at = xdmf.find("results.h5:/"); at != std::string::npos;
       at = xdmf.find("results.h5:/", at + 1)) {
    const std::size_t end = xdmf.find('<', at);
    const std::string path = xdmf.substr(at + 12, end - at - 12);
    EXPECT_GT(H5Lexists(f.get(), path.c_str(), H5P_DEFAULT), 0) << path;
    ++items;
  }
  EXPECT_EQ(items,
            2u * (3u + 10u + 1u + 1u + 1u + 10u + 2u));  // geometry, fields, eps_s, omega, viscous
                                                         // dissipation, state, kind and id
}

TEST_F(ResultsTest, AResumedFileNamesOnlyTheFieldsItsEarlierSnapshotsHold) {
  // A snapshot written by a build without viscous_dissipation, resumed by this one: the sidecar
  // must not send ParaView to a dataset that is not there.
  const Study s = short_study();
  RunOptions options;
  options.results_dir = dir_.string();
  run_study(s, options);
  const std::string h5 = (dir_ / "results.h5").string();
  {
    const io::Handle f = io::open_file_rw(h5);
    ASSERT_GE(H5Ldelete(f.get(), "snapshots/0000/viscous_dissipation", H5P_DEFAULT), 0);
  }
  const Assembled a = assemble(s.params);
  io::ResultsWriter::reopen(dir_.string(), 1, a.sim->particles(), {});
  std::ifstream in(dir_ / "results.xdmf");
  std::stringstream text;
  text << in.rdbuf();
  const std::string xdmf = text.str();
  EXPECT_EQ(xdmf.find("0000/viscous_dissipation"), std::string::npos);
  EXPECT_NE(xdmf.find("0000/omega_xy"), std::string::npos);
  const io::Handle f = io::open_file_read(h5);
  for (std::size_t at = xdmf.find("results.h5:/"); at != std::string::npos;
       at = xdmf.find("results.h5:/", at + 1)) {
    const std::size_t end = xdmf.find('<', at);
    const std::string path = xdmf.substr(at + 12, end - at - 12);
    EXPECT_GT(H5Lexists(f.get(), path.c_str(), H5P_DEFAULT), 0) << path;
  }
}

TEST_F(ResultsTest, AFailedRunKeepsWhatItWroteAndSaysSo) {
  Study s = short_study();
  s.params.set("numerics.cfl", 2.0, {"test", 0});
  RunOptions options;
  options.results_dir = dir_.string();
  EXPECT_THROW(run_study(s, options), RunError);
  const std::string h5 = (dir_ / "results.h5").string();
  const io::Handle f = io::open_file_read(h5);
  EXPECT_EQ(io::read_string_attribute(f.get(), "status", h5), "failed");
  EXPECT_NE(io::read_string_attribute(f.get(), "error", h5).find("failed the '"), std::string::npos);
  EXPECT_FALSE(io::has_link(f.get(), "metrics"));
}

TEST_F(ResultsTest, AnUnwritableDirectoryIsARunError) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "file") << "x";
  EXPECT_THROW(io::ResultsWriter((dir_ / "file" / "sub").string(), "s", {}), RunError);
}

}  // namespace
}  // namespace caldera
