// The fixed-size Kalman path (kalman_step / kalman_predict for orders 2 and 3, sequential scalar
// updates) against the generic max-size reference (kalman_step_generic / kalman_predict_generic, the
// joint update on the accepted channels), over recorded gait:
// the two Plug-in-Gait trials of data/btk_plugingait (sound side = left), through the CLME level
// preset's regression (order 2, with the gated innovations that preset gives on this data) and as
// (angle, velocity, acceleration) measurements of the recorded knee (order 3). Both gain modes, with
// and without the velocity-offset state, float and double. Same fault bits at every sample; state and covariance within
// a stated rounding tolerance.
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "tandem/core/clme.hpp"
#include "tandem/core/kalman.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/table.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

struct Trial {
  std::vector<double> t, hip, knee, hip_v, knee_v, pknee, pknee_v, pknee_a;
};

std::vector<double> diff(const std::vector<double>& x, const std::vector<double>& t) {
  std::vector<double> v(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::size_t a = i > 0 ? i - 1 : i, b = i + 1 < x.size() ? i + 1 : i;
    v[i] = (x[b] - x[a]) / (t[b] - t[a]);
  }
  return v;
}

Trial load_trial(const std::string& rel) {
  const io::Table tab = io::read_table(test::repo_path(rel));
  Trial tr;
  const double d2r = kPi<double> / 180.0;
  auto col = [&](const char* name, double f) {
    const Eigen::VectorXd c = tab.column(name);
    std::vector<double> v(static_cast<std::size_t>(c.size()));
    for (Eigen::Index i = 0; i < c.size(); ++i) v[static_cast<std::size_t>(i)] = c(i) * f;
    return v;
  };
  tr.t = col("time_s", 1.0);
  tr.hip = col("hip_flexion_l_deg", d2r);
  tr.knee = col("knee_flexion_l_deg", d2r);
  tr.pknee = col("knee_flexion_r_deg", d2r);
  tr.hip_v = diff(tr.hip, tr.t);
  tr.knee_v = diff(tr.knee, tr.t);
  tr.pknee_v = diff(tr.pknee, tr.t);
  tr.pknee_a = diff(tr.pknee_v, tr.t);
  return tr;
}

const char* const kTrials[] = {"data/btk_plugingait/PiG_Motion3_FF_angles.csv",
                               "data/btk_plugingait/PiG_Motion-FlatFoot-Full_angles.csv"};

struct Diff {
  double max_rel = 0;       // max |fast - generic| / (1 + |generic|) over x and P
  std::size_t faulty = 0;   // samples with fault bits
  std::size_t steps = 0;
};

template <typename S>
void compare_step(const KalmanParams<S>& p, KalmanState<S>& fast, KalmanState<S>& ref, const KfVec<S>& z, S dt,
                  Diff& d, const std::string& where) {
  const std::uint32_t ff = kalman_step(p, fast, z, dt);
  const std::uint32_t fr = kalman_step_generic(p, ref, z, dt);
  ASSERT_EQ(ff, fr) << where;
  ASSERT_EQ(fast.initialised, ref.initialised);
  ASSERT_EQ(fast.consecutive_gated, ref.consecutive_gated) << where;
  for (Eigen::Index i = 0; i < ref.x.size(); ++i) {
    d.max_rel = std::max(d.max_rel, std::fabs(double(fast.x(i)) - double(ref.x(i))) / (1.0 + std::fabs(double(ref.x(i)))));
    for (Eigen::Index j = 0; j < ref.P.cols(); ++j)
      d.max_rel =
          std::max(d.max_rel, std::fabs(double(fast.P(i, j)) - double(ref.P(i, j))) / (1.0 + std::fabs(double(ref.P(i, j)))));
    ASSERT_EQ(fast.P(i, 0), fast.P(0, i));  // still exactly symmetric
  }
  d.faulty += ff != 0;
  ++d.steps;
}

template <typename S>
class KalmanFastPath : public ::testing::Test {};
TYPED_TEST_SUITE(KalmanFastPath, test::Scalars);

// Rounding tolerance of the comparison (relative, per element of x and P, over a whole trial).
template <typename S>
constexpr double kFastPathTol = test::tol<S>(1e-13, 2e-5);  // measured: 3.3e-15, 1.5e-6

// Both gain modes, with and without the velocity-offset state, unbounded (bounds are one shared
// function, kalman_bound) and bounded to the preset's range.
TYPED_TEST(KalmanFastPath, Order2ClmeRegressionMatchesGenericOverRecordedGait) {
  using S = TypeParam;
  const io::LoadedClme<S> L = io::load_clme<S>(test::repo_path("params/clme/vallery2009_level.json"));
  for (int variant = 0; variant < 8; ++variant) {
    const KalmanGainMode mode = variant & 1 ? KalmanGainMode::kSteadyState : KalmanGainMode::kTimeVarying;
    KalmanParams<S> kp = L.params.kalman[0];
    kp.mode = mode;
    kp.velocity_bias = (variant & 2) != 0;
    kp.bias_process_noise = S(deg2rad(deg2rad(1e4)));
    kp.bias_initial_sd = S(deg2rad(300.0));
    if (variant & 4) {
      kp.angle_min = -std::numeric_limits<S>::infinity();
      kp.angle_max = kp.velocity_abs_max = std::numeric_limits<S>::infinity();
    }
    ASSERT_TRUE(kalman_configure(kp).ok());
    ASSERT_EQ(kp.order, 2);
    for (const char* rel : kTrials) {
      const Trial tr = load_trial(rel);
      KalmanState<S> fast, ref;
      Diff d;
      for (std::size_t n = 0; n < tr.t.size(); ++n) {
        RegInVec<S> u(4);
        u << S(tr.hip[n]), S(tr.knee[n]), S(tr.hip_v[n]), S(tr.knee_v[n]);
        RegOutVec<S> y;
        clme_regress(L.params.mapping, u, y);
        const S dt = n == 0 ? kp.nominal_dt : S(tr.t[n]) - S(tr.t[n - 1]);
        compare_step(kp, fast, ref, KfVec<S>(y), dt, d, std::string(rel) + " sample " + std::to_string(n));
        if (n % 7 == 3) {  // a prediction without measurement now and then (invalid input)
          kalman_predict(kp, fast, dt);
          kalman_predict_generic(kp, ref, dt);
        }
      }
      EXPECT_LE(d.max_rel, kFastPathTol<S>) << rel << " variant " << variant;
      if (!kp.velocity_bias) {
        EXPECT_GT(d.faulty, 0u) << "the trial should exercise the gates (it does with this preset)";
      }
      std::printf("[ fast path ] order 2, %s%s%s, %s: %zu steps (%zu with faults), max rel. diff %.3g\n",
                  mode == KalmanGainMode::kTimeVarying ? "time-varying" : "steady-state",
                  kp.velocity_bias ? ", velocity offset" : "", variant & 4 ? ", unbounded" : "", rel, d.steps, d.faulty,
                  d.max_rel);
    }
  }
}

TYPED_TEST(KalmanFastPath, Order3RecordedKneeMatchesGeneric) {
  using S = TypeParam;
  for (int variant = 0; variant < 4; ++variant) {
    const KalmanGainMode mode = variant & 1 ? KalmanGainMode::kSteadyState : KalmanGainMode::kTimeVarying;
    KalmanParams<S> kp;
    kp.velocity_bias = (variant & 2) != 0;
    kp.bias_process_noise = S(0.5);
    kp.bias_initial_sd = S(1.0);
    kp.order = 3;
    kp.nominal_dt = S(0.01);
    kp.process_noise = S(2000);
    kp.R = KfMat<S>::Zero(3, 3);
    kp.R(0, 0) = S(1e-4);
    kp.R(1, 1) = S(0.05);
    kp.R(2, 2) = S(20);
    kp.R(0, 1) = kp.R(1, 0) = S(1e-3);
    kp.gate_chi2 = S(30);
    kp.mode = mode;
    ASSERT_TRUE(kalman_configure(kp).ok());
    for (const char* rel : kTrials) {
      const Trial tr = load_trial(rel);
      KalmanState<S> fast, ref;
      Diff d;
      for (std::size_t n = 0; n < tr.t.size(); ++n) {
        KfVec<S> z(3);
        z << S(tr.pknee[n]), S(tr.pknee_v[n] + (kp.velocity_bias ? 0.5 : 0.0)), S(tr.pknee_a[n]);
        const S dt = n == 0 ? kp.nominal_dt : S(tr.t[n]) - S(tr.t[n - 1]);
        compare_step(kp, fast, ref, z, dt, d, std::string(rel) + " sample " + std::to_string(n));
      }
      EXPECT_LE(d.max_rel, kFastPathTol<S>) << rel << " variant " << variant;
      std::printf("[ fast path ] order 3, %s%s, %s: %zu steps (%zu with faults), max rel. diff %.3g\n",
                  mode == KalmanGainMode::kTimeVarying ? "time-varying" : "steady-state",
                  kp.velocity_bias ? ", velocity offset" : "", rel, d.steps, d.faulty, d.max_rel);
    }
  }
}

TYPED_TEST(KalmanFastPath, NonPositiveDefiniteInnovationResetsLikeGeneric) {
  using S = TypeParam;
  KalmanParams<S> kp;
  kp.order = 2;
  kp.process_noise = S(1);
  kp.R = KfMat<S>::Identity(2, 2) * S(1e-3);
  ASSERT_TRUE(kalman_configure(kp).ok());
  KalmanState<S> fast, ref;
  KfVec<S> z(2);
  z << S(0.1), S(0.2);
  Diff d;
  compare_step(kp, fast, ref, z, S(0.001), d, "init");
  // a corrupted covariance (as after a memory fault): P + R not positive definite
  fast.P(0, 0) = ref.P(0, 0) = S(-1);
  compare_step(kp, fast, ref, z, S(0.001), d, "corrupted");
  EXPECT_EQ(d.faulty, 1u);
  EXPECT_EQ(fast.P(0, 0), kp.R(0, 0));  // reset to the measurement
  // a non-finite measurement
  z(1) = std::numeric_limits<S>::infinity();
  compare_step(kp, fast, ref, z, S(0.001), d, "inf");
  EXPECT_EQ(d.faulty, 2u);
}

}  // namespace
}  // namespace tandem
