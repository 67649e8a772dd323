// theta tracks psi (Mullet, Segall & Favero Neto 2023, Fig. 5A): on a coarse, shallow box
// (H = 0.1 m, B = 0.2 m, dx = 4 mm, 25 particles deep) of associative sand, phi = psi = 10 and 30
// degrees, the top-20 shear-band angle lies within 5 degrees of psi. The box is twice as wide as
// deep so that the two bands, leaning over the trapdoor at psi, do not meet below the surface
// (Eq. 36: they would where H/B = 1/(2 tan psi), 0.87 for psi = 30 degrees). It is measured at
// delta = 0.05 H, the displacement of the paper's Fig. 4 (1 cm at H = 0.2 m).
//
// The same runs check what the argument for theta = psi rests on: the band's plastic strain
// dilates in the plane at psi. The Drucker-Prager potential's cone, matched to Mohr-Coulomb in
// plane strain, gives a plastic strain of dilation over in-plane shear
// 3 alpha_psi / sqrt(2 - 3 alpha_psi^2) = sin psi once the out-of-plane plastic strain stops
// growing (eps_zz = 0 in total, so sigma_zz settles where the flow has no zz part). Nothing in the
// code imposes that ratio; the flow reaches it.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

#include "io/hdf5.hpp"
#include "study/runner.hpp"
#include "support/study.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;

struct Lowered {
  stage::Metrics metrics;
  double dilation_ratio = 0.0;  ///< plastic dilation over in-plane shear in the band (see above)
  double zz_share = 0.0;        ///< |eps_p zz| over the in-plane shear, the same particles
};

/// The plastic strain of the 50 soil particles of largest accumulated shear strain at the end
/// of the run: sums of its in-plane dilation, its in-plane shear sqrt((xx - yy)^2 + (2 xy)^2) and
/// |zz|, as the two ratios of Lowered.
void band_plastic_strain(const std::string& results, Lowered& out) {
  const io::Handle file = io::open_file_read(results);
  const io::Handle snapshots = io::open_group(file.get(), "snapshots", results);
  const std::vector<std::string> names = io::link_names(snapshots.get(), results);
  ASSERT_FALSE(names.empty()) << results;
  const io::Handle last = io::open_group(snapshots.get(), names.back(), results);
  const auto column = [&](const char* name) { return io::read_doubles(last.get(), name, results); };
  const std::vector<std::uint8_t> kind = io::read_uint8s(last.get(), "kind", results);
  const std::vector<double> es = column("shear_strain"), xx = column("ep_xx"), yy = column("ep_yy"),
                            zz = column("ep_zz"), xy = column("ep_xy");
  std::vector<std::size_t> soil;
  for (std::size_t i = 0; i < kind.size(); ++i) {
    if (kind[i] == 0) soil.push_back(i);
  }
  constexpr std::size_t kBand = 50;
  ASSERT_GE(soil.size(), kBand);
  // Largest strain first; ties by index, so that the choice is the same on every run.
  std::partial_sort(soil.begin(), soil.begin() + kBand, soil.end(),
                    [&](std::size_t a, std::size_t b) { return es[a] > es[b] || (es[a] == es[b] && a < b); });
  double dilation = 0.0, shear = 0.0, out_of_plane = 0.0;
  for (std::size_t k = 0; k < kBand; ++k) {
    const std::size_t i = soil[k];
    dilation += xx[i] + yy[i];
    shear += std::hypot(xx[i] - yy[i], 2.0 * xy[i]);
    out_of_plane += std::abs(zz[i]);
  }
  ASSERT_GT(shear, 0.0);
  out.dilation_ratio = dilation / shear;
  out.zz_share = out_of_plane / shear;
}

Lowered lower_associative(double psi) {
  const Study s = testing::make_study("theta", {{"scene.L", 0.4},
                                                {"scene.H", 0.1},
                                                {"scene.B", 0.2},
                                                {"scene.dx", 0.004},
                                                {"material.model", std::string("drucker-prager")},
                                                {"material.E", 1e6},
                                                {"material.phi0", psi},
                                                {"material.psi0", psi},
                                                {"stages.lowering.speed", 0.05},
                                                {"stages.lowering.delta_max", 0.005}});
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(::testing::TempDir()) / (std::string("caldera_theta_") + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunOptions options;
  options.results_dir = dir.string();
  Lowered out;
  const RunResult r = run_study(s, options);
  out.metrics = r.metrics;
  band_plastic_strain(r.results_file, out);
  fs::remove_all(dir);
  return out;
}

void expect_theta_near_psi(double psi) {
  const Lowered run = lower_associative(psi);
  const stage::Metrics& m = run.metrics;
  EXPECT_NEAR(m.at("theta_left"), psi, 5.0);
  EXPECT_NEAR(m.at("theta_right"), psi, 5.0);
  // The box and the loading are symmetric; the sums are not taken in mirrored order, so the two
  // sides may differ by rounding that the flow amplifies, but not by much.
  EXPECT_NEAR(m.at("theta_left"), m.at("theta_right"), 1.0);
  // 0.01 in the ratio is 0.6 degrees of psi at 10 and 0.7 at 30.
  const double sin_psi = std::sin(psi * std::numbers::pi / 180.0);
  EXPECT_NEAR(run.dilation_ratio, sin_psi, 0.01) << "the band does not dilate at psi in the plane";
  EXPECT_LT(run.zz_share, 0.02) << "the band's plastic strain keeps an out-of-plane part";
}

TEST(Theta, TracksPsiAt10Degrees) { expect_theta_near_psi(10.0); }
TEST(Theta, TracksPsiAt30Degrees) { expect_theta_near_psi(30.0); }

}  // namespace
}  // namespace caldera
