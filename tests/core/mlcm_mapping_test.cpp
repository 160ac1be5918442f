// MLCM equations by hand with the paper's numbers (paper 2: Eq. 1-3, 9, 11-14; Sec. III-B).
#include <cmath>

#include "tandem/core/mlcm.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

template <typename S>
class MlcmEquations : public ::testing::Test {};
TYPED_TEST_SUITE(MlcmEquations, test::Scalars);

TYPED_TEST(MlcmEquations, NormalisationMapsAprioriRangesToMinusOneOne) {
  using S = TypeParam;
  const S lo = deg2rad(S(-20)), hi = deg2rad(S(35));
  const double e = test::tol<S>(1e-12, 1e-6);
  EXPECT_NEAR(double(mlcm_normalise(lo, lo, hi)), -1.0, e);
  EXPECT_NEAR(double(mlcm_normalise(hi, lo, hi)), 1.0, e);
  EXPECT_NEAR(double(mlcm_normalise(deg2rad(S(7.5)), lo, hi)), 0.0, e);   // midpoint
  EXPECT_NEAR(double(mlcm_normalise(deg2rad(S(13)), lo, hi)), 0.2, e);    // 2*33/55 - 1
  // Eq. 3 both ways, knee -5..65 deg: 0 -> 30 deg
  const S klo = deg2rad(S(-5)), khi = deg2rad(S(65));
  EXPECT_NEAR(double(rad2deg(mlcm_denormalise(S(0), klo, khi))), 30.0, test::tol<S>(1e-9, 1e-4));
  EXPECT_NEAR(double(mlcm_normalise(mlcm_denormalise(S(0.37), klo, khi), klo, khi)), 0.37, e);
}

TYPED_TEST(MlcmEquations, DefaultMappingIsThePapersPhiWithSpeedInMetresPerSecond) {
  using S = TypeParam;
  const MlcmMapping<S> m;
  // Phi = (B00 B10 B01 B11 B02 B12) = (-0.7104 0.0124 -0.8533 0.0595 1.7419 -0.0622), v in km/h.
  EXPECT_EQ(m.b0[0], S(-0.7104));
  EXPECT_EQ(m.b0[1], S(-0.8533));
  EXPECT_EQ(m.b0[2], S(1.7419));
  const double e = test::tol<S>(1e-12, 1e-6);
  EXPECT_NEAR(double(m.b1[0]), 0.0124 * 3.6, e);
  EXPECT_NEAR(double(m.b1[1]), 0.0595 * 3.6, e);
  EXPECT_NEAR(double(m.b1[2]), -0.0622 * 3.6, e);
  // C_m(v) with v in m/s equals C_m with v in km/h: 3 km/h
  const S v = kmh2ms(S(3));
  EXPECT_NEAR(double(m.b0[0] + m.b1[0] * v), -0.7104 + 0.0124 * 3, e);
}

TYPED_TEST(MlcmEquations, PolynomialMappingByHand) {
  using S = TypeParam;
  const MlcmMapping<S> m;
  const double e = test::tol<S>(1e-9, 2e-4);
  // hip 13 deg, v = 2 km/h: h = 0.2; C0 = -0.7104 + 0.0248 = -0.6856, C1 = -0.8533 + 0.1190 = -0.7343,
  // C2 = 1.7419 - 0.1244 = 1.6175; y = -0.6856 - 0.14686 + 0.0647 = -0.76776;
  // knee = -5 + (1 - 0.76776)/2 * 70 = 3.1284 deg
  EXPECT_NEAR(double(mlcm_poly(m, S(0.2), kmh2ms(S(2)))), -0.76776, e);
  EXPECT_NEAR(double(rad2deg(mlcm_map(m, deg2rad(S(13)), kmh2ms(S(2))))), 3.1284, test::tol<S>(1e-7, 2e-3));
  // hip -15 deg (late stance extension), v = 3 km/h: h = -9/11; C = (-0.6732, -0.6748, 1.5553);
  // y = -0.6732 + 0.6748*9/11 + 1.5553*81/121 = 0.920060; knee = -5 + 1.920060*35 = 62.2021 deg
  EXPECT_NEAR(double(rad2deg(mlcm_map(m, deg2rad(S(-15)), kmh2ms(S(3))))), 62.2021, test::tol<S>(1e-4, 2e-3));
  // Subject 4 ranges (hip -25..35, knee -5..70), hip 25 deg, 4.5 km/h: h = 2/3,
  // C = (-0.6546, -0.58555, 1.4620); y = -0.6546 - 0.390367 + 0.649778 = -0.395189; knee = 17.6804 deg
  MlcmMapping<S> m4;
  m4.hip_min = deg2rad(S(-25));
  m4.knee_max = deg2rad(S(70));
  EXPECT_NEAR(double(rad2deg(mlcm_map(m4, deg2rad(S(25)), kmh2ms(S(4.5))))), 17.6804, test::tol<S>(1e-4, 2e-3));
}

TYPED_TEST(MlcmEquations, MotionLagEquationNineEqualsStrideFormFourteen) {
  using S = TypeParam;
  const MlcmLagParams<S> lp;  // A0 = 0.2681, A1 = -0.0310 per km/h, A2 = 0.1077
  // The unit conversion that turns Eq. 9 into Eq. 14: 0.0310 * 3.6 = 0.1116 (s per m)
  EXPECT_NEAR(double(lp.a1), -0.1116, test::tol<S>(1e-15, 1e-7));
  // Eq. 9 in the paper's units, v = 3 km/h, T = 1.1 s: 0.2681 - 0.0310*3*1.1 + 0.1077*1.1 = 0.28427 s
  const double tau9_paper = 0.2681 - 0.0310 * 3 * 1.1 + 0.1077 * 1.1;
  EXPECT_NEAR(tau9_paper, 0.28427, 1e-12);
  const S v = kmh2ms(S(3)), T = S(1.1);
  EXPECT_NEAR(double(mlcm_lag(lp, v, T)), 0.28427, test::tol<S>(1e-12, 1e-6));
  // Eq. 14: tau = 0.2681 - 0.1116 x_stride + 0.1077 T with x_stride = v T (m)
  const S x = v * T;
  EXPECT_NEAR(double(mlcm_lag_stride(lp, x, T)), 0.28427, test::tol<S>(1e-12, 1e-6));
  EXPECT_NEAR(double(mlcm_lag_stride(lp, x, T)), double(mlcm_lag(lp, v, T)), test::tol<S>(1e-15, 1e-7));
  // and over the whole accepted range
  for (double kmh = 1.5; kmh <= 4.5; kmh += 0.5)
    for (double per = 0.9; per <= 2.0; per += 0.1) {
      const S vv = kmh2ms(S(kmh)), TT = S(per);
      const double paper = 0.2681 - 0.0310 * kmh * per + 0.1077 * per;
      EXPECT_NEAR(double(mlcm_lag(lp, vv, TT)), paper, test::tol<S>(1e-12, 1e-6));
      EXPECT_NEAR(double(mlcm_lag_stride(lp, vv * TT, TT)), paper, test::tol<S>(1e-12, 1e-6));
    }
}

TYPED_TEST(MlcmEquations, StrideAndSpeedFromHipExtremesByHand) {
  using S = TypeParam;
  // Eq. 11: l = 1.0 m, theta_max = 25 deg, theta_min = -15 deg:
  // x = 2 (0.4226183 + 0.2588190) = 1.3628746 m; Eq. 12 with T = 1.1 s: 1.2389769 m/s = 4.4603 km/h
  const S x = stride_length(S(1.0), deg2rad(S(25)), deg2rad(S(-15)));
  EXPECT_NEAR(double(x), 1.3628746, test::tol<S>(1e-7, 1e-5));
  EXPECT_NEAR(double(ms2kmh(x / S(1.1))), 4.4603169, test::tol<S>(1e-6, 1e-4));
  // sin|theta_min|: the sign of the minimum does not matter
  EXPECT_EQ(stride_length(S(1.0), deg2rad(S(25)), deg2rad(S(15))), x);
}

TYPED_TEST(MlcmEquations, StandstillFallbackSpeedIsThePapersThreePointThreeKmh) {
  using S = TypeParam;
  // Sec. IV-B.3: standing, theta_max = 20, theta_min = -10 deg, T = 0.9 s: "approximately 3.3 km/h"
  // for Subject 4 (l = 0.805 m): x = 1.61 (0.3420201 + 0.1736482) = 0.8302260 m -> 3.3209 km/h
  GaitEstimatorParams<S> g;
  g.leg_length = S(0.805);
  const GaitEstimate<S> e = gait_fallback(g);
  EXPECT_NEAR(double(rad2deg(e.hip_max)), 20.0, test::tol<S>(1e-12, 1e-5));
  EXPECT_NEAR(double(rad2deg(e.hip_min)), -10.0, test::tol<S>(1e-12, 1e-5));
  EXPECT_NEAR(double(e.period), 0.9, test::tol<S>(1e-15, 1e-7));
  EXPECT_NEAR(double(e.stride), 0.8302260, test::tol<S>(1e-7, 1e-5));
  EXPECT_NEAR(double(ms2kmh(e.speed)), 3.3209, test::tol<S>(1e-4, 1e-3));
  EXPECT_FALSE(e.walking);
}

TYPED_TEST(MlcmEquations, TorqueLawIsEquationThirteenThroughTheJointController) {
  using S = TypeParam;
  // Kp = 4.5 N m/deg, Kd = 0.3 N m s/deg (Table II, Subject 1, stance), i = 50.
  JointControllerParams<S> g;
  g.kp = S(4.5) / deg2rad(S(1));
  g.kd = S(0.3) / deg2rad(S(1));
  g.torque_limit = S(110);
  g.transmission_ratio = S(50);
  // theta_d = 10 deg, motor at 400 deg -> joint 8 deg; dtheta_d = 100 deg/s, motor 4500 deg/s -> 90 deg/s
  // M = 4.5*2 + 0.3*10 = 12 N m
  const JointState<S> q = joint_from_motor(g, deg2rad(S(400)), deg2rad(S(4500)));
  EXPECT_NEAR(double(rad2deg(q.angle)), 8.0, test::tol<S>(1e-9, 1e-4));
  std::uint32_t f = 0;
  EXPECT_NEAR(double(joint_torque(g, deg2rad(S(10)), deg2rad(S(100)), q, f)), 12.0, test::tol<S>(1e-9, 1e-3));
  EXPECT_EQ(f, 0u);
  // 4.5 N m/deg = 257.831 N m/rad
  EXPECT_NEAR(double(g.kp), 257.8310078, test::tol<S>(1e-6, 1e-2));
}

}  // namespace
}  // namespace tandem
