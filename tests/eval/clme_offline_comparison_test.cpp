// The offline CLME comparison of `tandem demo` (eval::compare_clme_offline, fit_clme_on,
// clme_offline_errors) on synthetic gait whose other knee is a known linear function of the sound
// hip and knee plus a known disturbance: with the true mapping the raw Eq. 1 error is exactly the
// disturbance's RMS; fitted on another file the mapping is recovered and the error stays near it.
#include <cmath>

#include "tandem/eval/offline.hpp"
#include "tandem/io/params.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

constexpr double kTwoPi = 2 * 3.14159265358979323846;
constexpr double kR2D = 180.0 / 3.14159265358979323846;

// angle = 0.5 hip + 0.8 knee + 0.1 rad, velocity = its derivative (analytic); a 7.3 Hz disturbance of 0.01 rad
// (not in the inputs' 1 Hz gait) on the other knee, with a phase per file.
eval::SagittalTrial synthetic_trial(const std::string& name, double phase, Eigen::VectorXd* disturbance) {
  const Eigen::Index n = 600;  // 6 s at 100 Hz
  eval::SagittalTrial tr;
  tr.name = name;
  tr.t = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * 0.01);
  tr.H.resize(n, 4);
  tr.P.resize(n, 2);
  if (disturbance) disturbance->resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = tr.t(i), w = kTwoPi, wd = kTwoPi * 7.3;
    // harmonics as in real gait (with one frequency the four inputs would be linearly dependent)
    const double hip = 0.35 * std::sin(w * t) + 0.05 * std::sin(3 * w * t);
    const double knee = 0.5 + 0.3 * std::sin(w * t + 1.2) + 0.12 * std::sin(2 * w * t + 0.4);
    const double dhip = 0.35 * w * std::cos(w * t) + 0.15 * w * std::cos(3 * w * t);
    const double dknee = 0.3 * w * std::cos(w * t + 1.2) + 0.24 * w * std::cos(2 * w * t + 0.4);
    const double d = 0.01 * std::sin(wd * t + phase), dd = 0.01 * wd * std::cos(wd * t + phase);
    tr.H.row(i) << hip, knee, dhip, dknee;
    tr.P.row(i) << 0.5 * hip + 0.8 * knee + 0.1 + d, 0.5 * dhip + 0.8 * dknee + dd;
    if (disturbance) (*disturbance)(i) = d;
  }
  return tr;
}

ClmeParams<double> true_mapping() {
  ClmeParams<double> p = io::load_clme<double>(test::repo_path("params/clme/vallery2009_level.json")).params;
  p.mapping.K.setZero(2, 4);
  p.mapping.K(0, 0) = 0.5;
  p.mapping.K(0, 1) = 0.8;
  p.mapping.K(1, 2) = 0.5;
  p.mapping.K(1, 3) = 0.8;
  p.mapping.k.setZero(2);
  p.mapping.k(0) = 0.1;
  EXPECT_TRUE(p.configure().ok());
  return p;
}

TEST(ClmeOfflineComparison, TheTrueMappingsRawErrorIsTheDisturbancesRms) {
  Eigen::VectorXd d;
  const eval::SagittalTrial tr = synthetic_trial("a", 0.3, &d);
  const eval::ClmeOfflineErrors e = eval::clme_offline_errors(true_mapping(), tr);
  const double rms_deg = std::sqrt(d.squaredNorm() / static_cast<double>(d.size())) * kR2D;
  EXPECT_NEAR(e.raw_deg, rms_deg, 1e-9 * rms_deg);
  EXPECT_NEAR(rms_deg, 0.01 / std::sqrt(2.0) * kR2D, 0.02 * rms_deg);  // a sinusoid's RMS
  EXPECT_TRUE(std::isfinite(e.kf_deg) && std::isfinite(e.kf_degps));
}

TEST(ClmeOfflineComparison, FittedOnAnotherFileRecoversTheMapping) {
  const eval::SagittalTrial b = synthetic_trial("b", 2.0, nullptr);
  const ClmeParams<double> p = eval::fit_clme_on({b}, true_mapping());
  const ClmeParams<double> truth = true_mapping();
  EXPECT_LT((p.mapping.K - truth.mapping.K).cwiseAbs().maxCoeff(), 0.02);
  EXPECT_NEAR(p.mapping.k(0), 0.1, 0.01);
  // R from the residuals: the disturbance's variance (0.01^2 / 2 rad^2) on the angle
  EXPECT_NEAR(p.kalman[0].R(0, 0), 0.5e-4, 0.2e-4);
}

TEST(ClmeOfflineComparison, PresetOnEveryTrialAndLeaveOneFileOut) {
  Eigen::VectorXd da, db;
  const std::vector<std::vector<eval::SagittalTrial>> files = {{synthetic_trial("a", 0.3, &da)},
                                                               {synthetic_trial("b", 2.0, &db)}};
  const eval::ClmeOfflineComparison c = eval::compare_clme_offline(true_mapping(), files);
  ASSERT_EQ(c.preset.size(), 2u);
  ASSERT_EQ(c.leave_one_file_out.size(), 2u);
  EXPECT_EQ(c.preset[0].trial, "a");
  EXPECT_EQ(c.preset[1].trial, "b");
  EXPECT_EQ(c.leave_one_file_out[0].trial, "a");  // scored on a, fitted on b
  EXPECT_EQ(c.preset[0].samples, 600);
  const double rms_a = std::sqrt(da.squaredNorm() / 600.0) * kR2D, rms_b = std::sqrt(db.squaredNorm() / 600.0) * kR2D;
  EXPECT_NEAR(c.preset[0].errors.raw_deg, rms_a, 1e-9 * rms_a);
  EXPECT_NEAR(c.preset[1].errors.raw_deg, rms_b, 1e-9 * rms_b);
  // the mapping fitted on the other file: close to the true one, so the error stays near the disturbance's
  EXPECT_NEAR(c.leave_one_file_out[0].errors.raw_deg, rms_a, 0.15 * rms_a);
  EXPECT_NEAR(c.leave_one_file_out[1].errors.raw_deg, rms_b, 0.15 * rms_b);
  // one file: no leave-one-out rows
  EXPECT_TRUE(eval::compare_clme_offline(true_mapping(), {files[0]}).leave_one_file_out.empty());
}

}  // namespace
}  // namespace tandem
