// MLCM training (paper 2, Eq. 1-9): round trips on data generated from the paper's Phi and A
// (Sec. III-B), the lag search on a known shift, malformed inputs, save -> load, and (optional) the
// Moissenet 2019 speed patterns.
#include "tandem/fit/mlcm_fit.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "tandem/fit/mlcm_strides.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/mlcm_groups.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "mlcm_paper_groups.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

using fit::MlcmGroup;
using ::testing::HasSubstr;

// The paper's Phi and A and the generated groups: tests/fit/mlcm_paper_groups.hpp.
constexpr double kPiD = test::kPaperPi;
constexpr const auto& kPhi = test::kPaperPhi;
constexpr double kA0 = test::kPaperA0, kA1 = test::kPaperA1, kA2 = test::kPaperA2;
using test::hip_cycle_rad;
using test::make_group;
using test::paper_mapping;

// 7 speeds x 2 stride modes (periods), as the paper's 14 groups; returns the true lags in samples.
std::vector<MlcmGroup> paper_groups(std::vector<int>* lags = nullptr, int n = 200) {
  std::vector<MlcmGroup> gs;
  for (int s = 0; s < 7; ++s) {
    const double v = 0.4 + 0.14 * s;  // 0.4 .. 1.24 m/s (1.4 .. 4.5 km/h)
    for (double d : {0.20, 0.24}) {
      const int k = static_cast<int>(std::lround(n * (kA2 + kA1 * v + d)));
      std::string label(1, 'v');  // (no "literal" + std::string: GCC 12 -O3 -Wrestrict false positive)
      label.append(std::to_string(s)).append(d < 0.22 ? "_LS" : "_SS");
      gs.push_back(make_group(v, k, n, label));
      if (lags) lags->push_back(k);
    }
  }
  return gs;
}

TEST(MlcmFit, GeneratedGroupsHaveRealisticPeriods) {
  for (const MlcmGroup& g : paper_groups()) {
    EXPECT_GT(g.period_s, 0.9) << g.label;
    EXPECT_LT(g.period_s, 1.7) << g.label;
  }
}

TEST(MlcmFit, RecoversPaperPhiAndLagModelNoiseFree) {
  std::vector<int> lags;
  const auto gs = paper_groups(&lags);
  const fit::MlcmFitResult r = fit::fit_mlcm(gs, fit::MlcmRanges{});
  ASSERT_EQ(r.groups.size(), gs.size());
  for (std::size_t i = 0; i < gs.size(); ++i) {
    EXPECT_EQ(r.groups[i].search.lag_samples, lags[i]) << gs[i].label;
    EXPECT_NEAR(r.groups[i].search.correlation, 1.0, 1e-12);
    EXPECT_LT(r.groups[i].rmse_deg, 1e-9);
  }
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(r.phi(k), kPhi[k], 1e-6) << "Phi " << k;
  ASSERT_TRUE(r.lag_fitted);
  EXPECT_NEAR(r.lag.a0, kA0, 1e-6);
  EXPECT_NEAR(r.lag.a1, kA1, 1e-6);
  EXPECT_NEAR(r.lag.a2, kA2, 1e-6);
  EXPECT_LT(r.lag_rmse_s, 1e-9);
  // The mapping struct holds the same numbers as phi.
  EXPECT_EQ(r.mapping.b1[2], r.phi(5));
}

TEST(MlcmFit, NoisyDataWithinStatedTolerances) {
  std::vector<int> lags;
  auto gs = paper_groups(&lags);
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, deg2rad(0.5));  // 0.5 deg on hip and knee
  for (auto& g : gs)
    for (Eigen::Index i = 0; i < g.hip_rad.size(); ++i) {
      g.hip_rad(i) += noise(rng);
      g.knee_rad(i) += noise(rng);
    }
  const fit::MlcmFitResult r = fit::fit_mlcm(gs, fit::MlcmRanges{});
  for (std::size_t i = 0; i < gs.size(); ++i) {
    EXPECT_LE(std::abs(r.groups[i].search.lag_samples - lags[i]), 1.0) << gs[i].label;
    EXPECT_GT(r.groups[i].search.correlation, 0.99);
    EXPECT_LT(r.groups[i].rmse_deg, 2.5);  // 0.5 deg knee noise + hip noise x mapping slope
  }
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(r.phi(k), kPhi[k], 0.03) << "Phi " << k;
  EXPECT_NEAR(r.lag.a0, kA0, 0.02);
  EXPECT_NEAR(r.lag.a1, kA1, 0.01);
  EXPECT_NEAR(r.lag.a2, kA2, 0.02);
}

TEST(MlcmFit, LagSearchFindsKnownShift) {
  const int n = 101;
  MlcmGroup g;
  g.speed_ms = 1.0;
  g.period_s = 1.1;
  g.hip_rad.resize(n);
  for (int i = 0; i < n; ++i) g.hip_rad(i) = hip_cycle_rad(static_cast<double>(i) / n, 1.0);
  const MlcmMapping<double> m = paper_mapping();
  // Integer shift of 27 samples.
  g.knee_rad = fit::lagged_cyclic(g.hip_rad, 27).unaryExpr([&](double h) { return mlcm_map(m, h, 1.0); });
  fit::MlcmLagSearch s = fit::search_lag(g, fit::MlcmRanges{});
  EXPECT_EQ(s.lag_samples, 27);
  EXPECT_NEAR(s.lag_s, 27 * 1.1 / n, 1e-12);
  EXPECT_EQ(s.correlation_curve.size(), n);
  EXPECT_NEAR(s.coeffs[0], kPhi[0] + kPhi[1], 1e-9);  // C_0(1 m/s)
  EXPECT_NEAR(s.coeffs[2], kPhi[4] + kPhi[5], 1e-9);
  // A fractional shift (27.25 samples of an interpolated hip): found at a quarter-sample resolution.
  g.knee_rad = fit::lagged_cyclic(g.hip_rad, 27.25).unaryExpr([&](double h) { return mlcm_map(m, h, 1.0); });
  s = fit::search_lag(g, fit::MlcmRanges{}, 4);
  EXPECT_DOUBLE_EQ(s.lag_samples, 27.25);
  EXPECT_NEAR(s.correlation, 1.0, 1e-12);
}

// The lag search solves each candidate's quadratic from running sums (the Gram matrix of (1, h, h^2)
// does not change under cyclic shifts); search_lag_qr keeps the Householder QR per candidate. On the
// real marker strides of the three bundled Schreiber C3D files (6 strides, thigh inclination and hip
// joint angle), on the paper's generated groups and on a two-cycle record, at lag steps dt, dt/4 and
// dt/10: the same lag, the correlation curve within 1e-13, the coefficients within 1e-12 (measured:
// 1.0e-15 and 2.7e-15).
TEST(MlcmFit, LagSearchBySumsEqualsTheQrSearchOnRealStrides) {
  std::vector<MlcmGroup> gs;
  const std::string d = test::repo_path("data/schreiber2019_subset/");
  for (const char* f : {"2014001_C4_05.c3d", "2014001_C5_01.c3d", "2014004_C4_02.c3d"})
    for (io::Joint hip : {io::Joint::kThigh, io::Joint::kHip}) {
      fit::MlcmStrideOptions o;
      o.hip = hip;
      const auto g = fit::mlcm_groups_from_strides(io::sagittal_from_markers(io::read_c3d(d + f)), o);
      gs.insert(gs.end(), g.begin(), g.end());
    }
  ASSERT_EQ(gs.size(), 12u);
  const std::vector<MlcmGroup> paper = paper_groups(nullptr, 100);
  gs.insert(gs.end(), paper.begin(), paper.begin() + 4);
  MlcmGroup two = gs[0];  // two cycles of a stride, noise on the second
  two.cycles = 2;
  two.hip_rad.resize(200);
  two.knee_rad.resize(200);
  two.hip_rad << gs[0].hip_rad, (gs[0].hip_rad.array() + 0.01 * Eigen::ArrayXd::LinSpaced(100, -1, 1).sin()).matrix();
  two.knee_rad << gs[0].knee_rad, gs[0].knee_rad;
  gs.push_back(two);
  double worst_r = 0, worst_c = 0;
  for (int sub : {1, 4, 10})
    for (const MlcmGroup& g : gs) {
      const fit::MlcmLagSearch a = fit::search_lag(g, fit::MlcmRanges{}, sub);
      const fit::MlcmLagSearch b = fit::search_lag_qr(g, fit::MlcmRanges{}, sub);
      EXPECT_EQ(a.lag_samples, b.lag_samples) << g.label << " dt/" << sub;
      EXPECT_EQ(a.lag_s, b.lag_s) << g.label;
      ASSERT_EQ(a.correlation_curve.size(), b.correlation_curve.size());
      worst_r = std::max({worst_r, (a.correlation_curve - b.correlation_curve).cwiseAbs().maxCoeff(),
                          std::abs(a.correlation - b.correlation)});
      for (int k = 0; k < 3; ++k) worst_c = std::max(worst_c, std::abs(a.coeffs[k] - b.coeffs[k]));
    }
  std::printf("[ lag search ] sums vs QR over %zu groups x 3 lag steps: |dr| <= %.2g, |dc| <= %.2g\n", gs.size(),
              worst_r, worst_c);
  EXPECT_LT(worst_r, 1e-13);
  EXPECT_LT(worst_c, 1e-12);
}

TEST(MlcmFit, LagSearchOfAHipWithTwoValuesIsTheLinearFit) {
  // h takes two values: h^2 is affine in h and the 3x3 normal equations are singular; the sums
  // search fits the line (the same fitted knee), r = |r(h, knee)| at each lag.
  const int n = 40;
  const Eigen::ArrayXd i = Eigen::ArrayXd::LinSpaced(n, 0, n - 1);
  MlcmGroup g;
  g.speed_ms = g.period_s = 1.0;
  g.hip_rad = (i < 15).select(Eigen::ArrayXd::Constant(n, deg2rad(20.0)), deg2rad(-5.0)).matrix();
  g.knee_rad = (deg2rad(30.0) + deg2rad(25.0) * (2 * kPiD * (i - 6) / n).sin()).matrix();
  const fit::MlcmLagSearch s = fit::search_lag(g, fit::MlcmRanges{});
  for (Eigen::Index c = 0; c < n; ++c) {
    const Eigen::VectorXd h = fit::lagged_cyclic(g.hip_rad, static_cast<double>(c));
    const Eigen::VectorXd hc = h.array() - h.mean(), kc = g.knee_rad.array() - g.knee_rad.mean();
    EXPECT_NEAR(s.correlation_curve(c), std::abs(hc.dot(kc)) / std::sqrt(hc.squaredNorm() * kc.squaredNorm()), 1e-12) << c;
  }
  EXPECT_TRUE(std::isfinite(s.coeffs[0]) && std::isfinite(s.coeffs[1]) && s.coeffs[2] == 0);
}

TEST(MlcmFit, LagSearchAllocatesPerGroupNotPerCandidateLag) {
  const MlcmGroup g = paper_groups(nullptr, 100).front();
  auto allocations = [&](auto search, int sub) {
    test::AllocationCounter c;
    (void)search(g, fit::MlcmRanges{}, sub);
    return c.count();
  };
  // 100 vs 1,000 candidate lags: the same allocations (the records of the group and the curve)
  EXPECT_EQ(allocations(fit::search_lag, 1), allocations(fit::search_lag, 10));
#if !defined(TANDEM_TEST_SANITIZED)  // under ASan only operator new is counted, not Eigen's malloc
  EXPECT_GT(allocations(fit::search_lag_qr, 10), allocations(fit::search_lag_qr, 1) + 900);  // the QR: per candidate
#endif
}

TEST(MlcmFit, LaggedCyclicWrapsAndInterpolates) {
  Eigen::VectorXd x(5);
  x << 0, 1, 2, 3, 4;
  Eigen::VectorXd y = fit::lagged_cyclic(x, 2);  // out[i] = x[i - 2]
  EXPECT_EQ(y(0), 3);
  EXPECT_EQ(y(1), 4);
  EXPECT_EQ(y(2), 0);
  y = fit::lagged_cyclic(x, 0.5);  // halfway between x[i] and x[i-1]
  EXPECT_DOUBLE_EQ(y(3), 2.5);
  EXPECT_DOUBLE_EQ(y(0), 2.0);  // between x[0] = 0 and x[-1] = 4
  EXPECT_EQ(fit::lagged_cyclic(x, 5), x);
}

void expect_invalid(const std::vector<MlcmGroup>& gs, const std::string& what) {
  try {
    (void)fit::fit_mlcm(gs, fit::MlcmRanges{});
    ADD_FAILURE() << "no exception, expected: " << what;
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(what));
  }
}

TEST(MlcmFit, MalformedInputsNameTheProblem) {
  auto gs = paper_groups();
  expect_invalid({gs[0], gs[1]}, "at least 3 groups");
  auto bad = gs;
  bad[3].knee_rad.conservativeResize(150);
  expect_invalid(bad, "hip and knee lengths differ");
  bad = gs;
  bad[2].hip_rad(7) = std::nan("");
  expect_invalid(bad, "hip angle: non-finite");
  bad = gs;
  bad[4].speed_ms = 0;
  expect_invalid(bad, "speed");
  bad = gs;
  bad[1].period_s = -1;
  expect_invalid(bad, "period");
  bad = gs;
  for (auto& g : bad) g.speed_ms = 1.0;
  expect_invalid(bad, "same speed");
  // Lag model with a single period: (1, vT, T) rank deficient.
  bad = gs;
  for (auto& g : bad) g.period_s = 1.1;
  expect_invalid(bad, "Eq. 9");
  fit::MlcmFitOptions keep;
  keep.fit_lag_model = false;
  const auto r = fit::fit_mlcm(bad, fit::MlcmRanges{}, keep);
  EXPECT_FALSE(r.lag_fitted);
  EXPECT_EQ(r.lag.a0, keep.lag_template.a0);
  fit::MlcmRanges rr;
  rr.hip_max = rr.hip_min;
  EXPECT_THROW((void)fit::fit_mlcm(gs, rr), std::invalid_argument);
}

TEST(MlcmFit, SaveLoadRoundTrip) {
  const fit::MlcmFitResult r = fit::fit_mlcm(paper_groups(), fit::MlcmRanges{});
  const std::string tmpl = test::repo_path("params/mlcm/lv2024_subject1.json");
  const std::string out = test::temp_path("roundtrip.json");
  io::save_mlcm(out, r.mapping, r.lag, tmpl, "fit_test", "tests/fit/mlcm_fit_test.cpp");
  const io::LoadedMlcm<double> got = io::load_mlcm<double>(out);
  const io::LoadedMlcm<double> base = io::load_mlcm<double>(tmpl);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(got.params.mapping.b0[k], r.mapping.b0[k], 1e-14);
    EXPECT_NEAR(got.params.mapping.b1[k], r.mapping.b1[k], 1e-14);
  }
  EXPECT_NEAR(got.params.mapping.hip_min, r.mapping.hip_min, 1e-14);
  EXPECT_NEAR(got.params.mapping.knee_max, r.mapping.knee_max, 1e-14);
  EXPECT_NEAR(got.params.lag.a0, r.lag.a0, 1e-14);
  EXPECT_NEAR(got.params.lag.a1, r.lag.a1, 1e-14);
  EXPECT_NEAR(got.params.lag.a2, r.lag.a2, 1e-14);
  EXPECT_EQ(got.info.name, "fit_test");
  EXPECT_EQ(got.info.hip_angle_def, io::HipAngleDef::kThighInclination);  // kept from the template
  // Untrained fields come from the template.
  EXPECT_EQ(got.params.stance.kp, base.params.stance.kp);
  EXPECT_EQ(got.params.swing.kd, base.params.swing.kd);
  EXPECT_EQ(got.params.gait.leg_length, base.params.gait.leg_length);
  EXPECT_EQ(got.params.ref_max, base.params.ref_max);
  EXPECT_TRUE(got.stance_swing_gains);
  // Saving the paper's own values into a km/h file gives the printed numbers (B1m / 3.6).
  io::save_mlcm(out, base.params.mapping, base.params.lag, tmpl, "same", "test", "hip_joint");
  const io::LoadedMlcm<double> same = io::load_mlcm<double>(out);
  EXPECT_NEAR(same.params.mapping.b1[1], 0.0595 * 3.6, 1e-12);
  EXPECT_NEAR(same.params.lag.a1, -0.0310 * 3.6, 1e-12);
  EXPECT_EQ(same.info.hip_angle_def, io::HipAngleDef::kHipJoint);
  EXPECT_THROW(io::save_mlcm(out, base.params.mapping, base.params.lag, tmpl, "x", "y", "pelvis"), io::ParamError);
  std::filesystem::remove(out);
}

TEST(MlcmFit, SaveRejectsInvalidWithoutWriting) {
  const std::string tmpl = test::repo_path("params/mlcm/lv2024_subject1.json");
  const std::string out = test::temp_path("invalid.json");
  std::filesystem::remove(out);
  MlcmLagParams<double> lag;
  lag.a0 = -0.1;
  EXPECT_THROW(io::save_mlcm(out, paper_mapping(), lag, tmpl, "x", "y"), io::ParamError);
  MlcmMapping<double> m = paper_mapping();
  m.b0[1] = std::nan("");
  EXPECT_THROW(io::save_mlcm(out, m, MlcmLagParams<double>{}, tmpl, "x", "y"), io::ParamError);
  EXPECT_FALSE(std::filesystem::exists(out));
}

#ifdef TANDEM_CLI
// The command end to end: a long-format CSV of the generated groups -> `tandem fit mlcm` -> a
// parameter file holding the paper's Phi and A; errors exit non-zero and write nothing.
int run_cli(const std::string& args) { return std::system((std::string(TANDEM_CLI) + " " + args + " >/dev/null 2>&1").c_str()); }

TEST(MlcmFitCli, CsvToParameterFileRecoversPaperValues) {
  namespace fs = std::filesystem;
  const fs::path dir = test::test_temp_dir() / "cli";
  fs::create_directories(dir);
  const std::string csv = (dir / "groups.csv").string(), out = (dir / "fit.json").string();
  fs::remove(out);
  {
    std::FILE* f = std::fopen(csv.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(f, "group,speed_kmh,period_s,cycle_percent,hip_deg,knee_deg\n");
    const auto gs = paper_groups();
    for (std::size_t g = 0; g < gs.size(); ++g) {
      const Eigen::Index n = gs[g].hip_rad.size();
      for (Eigen::Index i = 0; i <= n; ++i)  // 0..100 %, the 100 % row repeating 0 %
        std::fprintf(f, "%zu,%.17g,%.17g,%.17g,%.17g,%.17g\n", g, gs[g].speed_ms * 3.6, gs[g].period_s,
                     100.0 * static_cast<double>(i) / static_cast<double>(n), rad2deg(gs[g].hip_rad(i % n)),
                     rad2deg(gs[g].knee_rad(i % n)));
    }
    std::fclose(f);
  }
  const std::string base = " --group-column group --speed-column speed_kmh --speed-unit km/h --period-column period_s"
                           " --phase-column cycle_percent --knee-column knee_deg";
  const std::string cols = base + " --hip-column hip_deg";
  EXPECT_EQ(run_cli("fit mlcm --help"), 0);
  EXPECT_NE(run_cli("fit mlcm --input " + csv + cols + " --output " + out), 0);  // no --hip-angle-def
  EXPECT_FALSE(fs::exists(out));
  // Phi in the paper's normalisation: the paper's hip range given
  EXPECT_EQ(run_cli("fit mlcm --input " + csv + cols + " --hip-angle-def thigh_inclination --hip-range -20,35 --output " +
                    out),
            0);
  const io::LoadedMlcm<double> got = io::load_mlcm<double>(out);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(got.params.mapping.b0[k], kPhi[2 * k], 1e-6);
    EXPECT_NEAR(got.params.mapping.b1[k], kPhi[2 * k + 1], 1e-6);
  }
  EXPECT_NEAR(got.params.lag.a0, kA0, 1e-6);
  EXPECT_NEAR(got.params.lag.a1, kA1, 1e-6);
  EXPECT_NEAR(got.params.lag.a2, kA2, 1e-6);
  // By default the hip range is the training data's and the speed range the training speeds (inside
  // the template's 1.5..4.5 km/h): other numbers in Phi, the same knee mapping (Eq. 2 is affine).
  double hip_lo = 1e9, hip_hi = -1e9, v_lo = 1e9, v_hi = -1e9;
  for (const auto& g : paper_groups()) {
    hip_lo = std::min(hip_lo, g.hip_rad.minCoeff());
    hip_hi = std::max(hip_hi, g.hip_rad.maxCoeff());
    v_lo = std::min(v_lo, g.speed_ms);
    v_hi = std::max(v_hi, g.speed_ms);
  }
  fs::remove(out);
  EXPECT_EQ(run_cli("fit mlcm --input " + csv + cols + " --hip-angle-def thigh_inclination --output " + out), 0);
  const MlcmParams<double> d = io::load_mlcm<double>(out).params;
  EXPECT_NEAR(d.mapping.hip_min, hip_lo, 1e-9);
  EXPECT_NEAR(d.mapping.hip_max, hip_hi, 1e-9);
  EXPECT_NEAR(d.gait.speed_min, std::max(v_lo, 1.5 / 3.6), 1e-9);
  EXPECT_NEAR(d.gait.speed_max, std::min(v_hi, 4.5 / 3.6), 1e-9);
  for (double hip_deg : {-15.0, 0.0, 12.5, 30.0})
    for (double v : {0.6, 1.0})
      EXPECT_NEAR(mlcm_map(d.mapping, deg2rad(hip_deg), v), mlcm_map(paper_mapping(), deg2rad(hip_deg), v), 1e-6)
          << hip_deg << " deg, " << v << " m/s";
  // Errors: non-zero exit, no file.
  fs::remove(out);
  EXPECT_NE(run_cli("fit mlcm --input " + csv + base + " --hip-column nope --output " + out), 0);
  EXPECT_NE(run_cli("fit mlcm --input " + csv + cols + " --output " + out + " --lag-subdivisions 0"), 0);
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}
#endif

// Optional: the 15 speeds of Moissenet et al. 2019 (model predictions of the hip joint angle, not the
// thigh inclination). Periods: the JSON's last 15 "Duration" values (pairing assumed, see
// docs/training.md).
TEST(MlcmFitSharedData, Moissenet15Speeds) {
  TANDEM_REQUIRE_SHARED(csv, "moissenet2019_speed_patterns/speed_patterns.csv");
  const auto gs = io::read_mlcm_groups(csv, test::moissenet_columns());
  ASSERT_EQ(gs.size(), 15u);
  EXPECT_EQ(gs[0].hip_rad.size(), 100);  // 101 samples, the 100 % one dropped
  const fit::MlcmFitResult r = fit::fit_mlcm(gs, fit::MlcmRanges{});
  for (const auto& g : r.groups) {
    std::printf("  Fr %-5s v %.3f m/s T %.3f s  lag %.3f s (%4.1f %%)  r %.4f  RMSE(Phi) %.2f deg\n", g.label.c_str(),
                g.speed_ms, g.period_s, g.search.lag_s, 100 * g.search.lag_s / g.period_s, g.search.correlation,
                g.rmse_deg);
    EXPECT_GT(g.search.correlation, 0.9) << g.label;
    EXPECT_GE(g.search.lag_s, 0);
    EXPECT_LT(g.search.lag_s, g.period_s);
  }
  std::printf("  Phi = %.4f %.4f %.4f %.4f %.4f %.4f (B1m per m/s); A = %.4f %.4f %.4f\n", r.phi(0), r.phi(1), r.phi(2),
              r.phi(3), r.phi(4), r.phi(5), r.lag.a0, r.lag.a1, r.lag.a2);
}

}  // namespace
}  // namespace tandem
