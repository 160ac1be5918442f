// The phase estimator of the real-time core (include/tandem/core/phase.hpp, docs/phase.md): the
// Fourier series against direct formulas, the portrait phase of a sinusoidal thigh (whose phase is
// known exactly), the load cell's alignment, every bad input's fault bit and behaviour, bounded and
// continuous references under adversarial input, no allocation, float against double.
#include "tandem/core/phase.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "test_util.hpp"

namespace tandem {
namespace {

constexpr double kPiD = 3.14159265358979323846;
constexpr double kDt = 1.0 / 512.0;  // exact in float and double
constexpr double kT = 1.0;           // s, stride period of the synthetic gait
constexpr double kCenter = 5.0, kAmp = 20.0;  // deg, thigh = center + amp cos(2 pi t / T)

double d2r(double d) { return d * kPiD / 180.0; }
double wrap(double x) { return x - std::floor(x + 0.5); }
// The estimator's bits of a command (the synthetic motor angle is constant, so the PD saturates).
template <typename C>
std::uint32_t est(const C& k) {
  return k.faults & ~std::uint32_t(kFaultTorqueLimited);
}

template <typename S>
using Typed = ::testing::Test;

// Parameters whose portrait matches the synthetic thigh exactly: centre, velocity scale 2 pi / T,
// no offset; knee = 30 + 20 cos(2 pi phase) deg (thigh terms zero).
template <typename S>
PhaseParams<S> sine_params(bool load) {
  PhaseParams<S> p;
  p.portrait.thigh_center = S(d2r(kCenter));
  p.portrait.velocity_scale = S(2 * kPiD / kT);
  p.portrait.amplitude = S(d2r(kAmp));
  p.portrait.velocity_cutoff = S(1000);
  p.observer.period_prior = S(kT);
  p.observer.variance.coef[0] = S(1e-4);
  p.load.use = load;
  p.load.heel_strike_phase = S(0);
  p.load.toe_off_phase = S(0.6);
  for (auto& term : p.knee.term) term.harmonics = 1;  // the thigh terms stay zero
  p.knee.term[0].coef[0] = S(d2r(30));
  p.knee.term[0].coef[1] = S(d2r(20));
  EXPECT_TRUE(p.configure().ok());
  return p;
}

// Sample i of the synthetic gait (phase = t / T + phase0, 0 where the thigh is most flexed); load in
// stance (phase 0..0.6) with a ripple so that the load cell is never bit-identical.
template <typename S>
Sample<S> sine_sample(int i, double period = kT, bool with_load = true, double phase0 = 0) {
  Sample<S> in;
  const double t = i * kDt, ph = t / period + phase0;
  in.t = S(t);
  in.seq = static_cast<std::uint32_t>(i);
  in.thigh_angle = S(d2r(kCenter + kAmp * std::cos(2 * kPiD * ph)));
  const double f = ph - std::floor(ph);
  in.load_fz = S((with_load && f < 0.6 ? 700.0 : 0.0) + 1.5 * std::sin(0.7 * i));
  in.motor_angle = S(d2r(20) * 50);
  return in;
}

TYPED_TEST_SUITE(Typed, test::Scalars);

TYPED_TEST(Typed, FourierSeriesEqualsTheDirectFormulaAndItsDerivative) {
  using S = TypeParam;
  PhaseFourier<S> f;
  f.harmonics = 3;
  const double c[7] = {0.3, -1.2, 0.7, 0.25, -0.4, 0.1, 0.05};
  for (int i = 0; i < 7; ++i) f.coef[i] = S(c[i]);
  for (double p : {0.0, 0.013, 0.25, 0.5, 0.777, 0.999}) {
    double want = c[0], dwant = 0;
    for (int h = 1; h <= 3; ++h) {
      want += c[2 * h - 1] * std::cos(2 * kPiD * h * p) + c[2 * h] * std::sin(2 * kPiD * h * p);
      dwant += 2 * kPiD * h * (-c[2 * h - 1] * std::sin(2 * kPiD * h * p) + c[2 * h] * std::cos(2 * kPiD * h * p));
    }
    S d = 0;
    EXPECT_NEAR(double(phase_fourier_eval(f, S(p), &d)), want, test::tol<S>(1e-12, 2e-5)) << p;
    EXPECT_NEAR(double(d), dwant, test::tol<S>(1e-10, 1e-4)) << p;
  }
}

TYPED_TEST(Typed, PortraitAngleEqualsAtan2OnTheWholeCircle) {
  using S = TypeParam;
  // every octant, the axes and diagonals, and radii from 1e-6 to 1e3 against the library atan2
  double worst = 0;
  for (int i = 0; i < 7200; ++i) {
    const double a = 2 * kPiD * i / 7200.0;
    for (double r : {1e-6, 0.3, 20.0, 1e3}) {
      const double x = r * std::cos(a), y = r * std::sin(a);
      double want = std::atan2(double(S(y)), double(S(x))) / (2 * kPiD);
      if (want < 0) want += 1;
      const double got = double(phase_portrait_angle(S(y), S(x)));
      ASSERT_GE(got, 0.0);
      ASSERT_LT(got, 1.0);
      double e = std::abs(got - want);
      e = std::min(e, 1 - e);  // 0 and 1 are the same angle
      worst = std::max(worst, e);
    }
  }
  EXPECT_LT(worst, test::tol<S>(3e-7, 5e-7)) << worst;  // 1.7e-6 rad = 2.7e-7 cycles
  EXPECT_GT(worst, 1e-9);  // a polynomial, not the library: the bound above is what it is tested for
  EXPECT_EQ(double(phase_portrait_angle(S(0), S(0))), 0.0);
  EXPECT_EQ(double(phase_portrait_angle(S(std::numeric_limits<double>::quiet_NaN()), S(1))), 0.0);
  EXPECT_EQ(double(phase_portrait_angle(S(1), S(std::numeric_limits<double>::quiet_NaN()))), 0.0);
  EXPECT_NEAR(double(phase_portrait_angle(S(1), S(0))), 0.25, 1e-6);
  EXPECT_NEAR(double(phase_portrait_angle(S(0), S(-1))), 0.5, 1e-6);
  EXPECT_NEAR(double(phase_portrait_angle(S(-1), S(0))), 0.75, 1e-6);
}

TYPED_TEST(Typed, SinusoidalThighGivesItsOwnPhaseAndTheTrainedKnee) {
  using S = TypeParam;
  const PhaseParams<S> p = sine_params<S>(false);
  PhaseController<S> c(p);
  int not_ready = 0;
  double max_phase_err = 0, max_ref_err = 0, max_vel_err = 0;
  for (int i = 0; i < 3 * 512; ++i) {
    const Command<S> k = c.step(sine_sample<S>(i));
    if (k.faults & kFaultNotReady) {
      ++not_ready;
      continue;
    }
    EXPECT_EQ(est(k), 0u) << i;
    const double t = i * kDt, truth = t / kT;
    max_phase_err = std::max(max_phase_err, std::abs(wrap(double(k.gait_phase) - truth)));
    const double q = d2r(30 + 20 * std::cos(2 * kPiD * truth));
    const double dq = -d2r(20) * 2 * kPiD / kT * std::sin(2 * kPiD * truth);
    max_ref_err = std::max(max_ref_err, std::abs(double(k.ref_angle) - q));
    max_vel_err = std::max(max_vel_err, std::abs(double(k.ref_velocity) - dq));
  }
  // not ready: the first sample (no velocity) and the blend from the safe angle (0.1 s)
  EXPECT_LE(not_ready, 1 + static_cast<int>(std::ceil(0.1 / kDt)) + 1);
  EXPECT_LT(max_phase_err, 0.004);          // cycles: the derivative's half-sample lag and the filter
  EXPECT_LT(max_ref_err, d2r(0.6));         // 20 deg x 2 pi x 0.004
  EXPECT_LT(max_vel_err, 0.05 * d2r(20) * 2 * kPiD);
}

// The step sums the maps and the knee terms from coefficient tables derived by configure() (zero
// beyond a series' harmonics, harmonics 1-4 straight-line, the rest by a loop): for every harmonic
// count, and maps of different counts, its values are those of phase_fourier_eval (std::cos / sin),
// the observer's first measurement (phase = psi + offset(psi), variance var(psi)) and the knee
// reference with its velocity at the output phase.
TYPED_TEST(Typed, StepEvaluatesTheMapsAndTheKneeAsTheDirectSeriesForEveryHarmonicCount) {
  using S = TypeParam;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const int counts[][3] = {{0, 0, 0}, {1, 6, 1}, {3, 5, 2}, {5, 3, 4}, {4, 4, 5}, {8, 0, 7}, {0, 8, 8}, {8, 8, 3}};
  for (const auto& n : counts) {
    PhaseParams<S> p = sine_params<S>(false);
    p.observer.offset.harmonics = n[0];
    p.observer.variance.harmonics = n[1];
    p.observer.offset.coef[0] = S(0.01);
    p.observer.variance.coef[0] = S(4e-3);
    for (int i = 1; i <= 2 * n[0]; ++i) p.observer.offset.coef[i] = S(0.01 * u(rng));
    for (int i = 1; i <= 2 * n[1]; ++i) p.observer.variance.coef[i] = S(1e-3 * u(rng));
    for (int j = 0; j < kPhaseKneeTerms; ++j) {
      p.knee.term[j].harmonics = n[2];
      p.knee.term[j].coef[0] = S(j == 0 ? d2r(40) : 0.2 * u(rng));
      for (int i = 1; i <= 2 * n[2]; ++i) p.knee.term[j].coef[i] = S((j == 0 ? d2r(3) : 0.05) * u(rng));
    }
    ASSERT_TRUE(p.configure().ok());
    PhaseController<S> c(p);
    bool checked_observer = false;
    int checked_knee = 0;
    for (int i = 0; i < 2 * 512; ++i) {
      const bool ready_before = c.state().observer_ready;
      const Command<S> k = c.step(sine_sample<S>(i));
      const PhaseState<S>& s = c.state();
      if (!ready_before && s.observer_ready) {  // the observer's start: phase = m, p00 = var(psi)
        const double psi = double(s.psi);
        // (the step's maps take cos / sin of psi from x / r, y / r: psi's own 2.7e-7 cycles of
        // polynomial error times the maps' slope is the tolerance; an exchanged coefficient is 1e-3)
        const double m = psi + double(phase_fourier_eval(p.observer.offset, S(psi)));
        const double var = std::max(double(phase_fourier_eval(p.observer.variance, S(psi))),
                                    double(p.observer.variance_floor));
        EXPECT_NEAR(wrap(double(s.phase) - m), 0.0, 1e-5) << n[0] << " " << i;
        EXPECT_NEAR(double(s.p00), var, 2e-6) << n[1] << " " << i;
        checked_observer = true;
      }
      if (!s.has_output || (k.faults & kFaultReferenceLimited)) continue;
      const S ph = s.phase_out;
      S d[kPhaseKneeTerms];
      double q[kPhaseKneeTerms];
      for (int j = 0; j < kPhaseKneeTerms; ++j) q[j] = double(phase_fourier_eval(p.knee.term[j], ph, &d[j]));
      const double x = double(s.x), y = double(s.y);  // inside the knee model's range here
      const double want = q[0] + q[1] * x + q[2] * y;
      const double want_vel = (double(d[0]) + double(d[1]) * x + double(d[2]) * y) * double(s.rate_out) +
                              q[1] * double(s.velocity) + q[2] * -double(s.accel) / double(p.portrait.velocity_scale);
      EXPECT_NEAR(double(k.raw_angle), want, test::tol<S>(1e-9, 2e-4)) << n[2] << " " << i;
      EXPECT_NEAR(double(k.raw_velocity), want_vel, test::tol<S>(1e-7, 5e-3) * (1 + std::abs(want_vel)))
          << n[2] << " " << i;
      ++checked_knee;
    }
    EXPECT_TRUE(checked_observer) << n[0];
    EXPECT_GT(checked_knee, 500) << n[2];
  }
}

TYPED_TEST(Typed, LoadCellEventsAlignABiasedPortrait) {
  using S = TypeParam;
  // The portrait's map says +0.08 cycles too much everywhere; heel strikes and toe offs are exact.
  auto mean_error = [](bool load) {
    PhaseParams<S> p = sine_params<S>(load);
    p.observer.offset.coef[0] = S(0.08);
    p.observer.variance.coef[0] = S(0.03 * 0.03);
    EXPECT_TRUE(p.configure().ok());
    PhaseController<S> c(p);
    double sum = 0, after_hs = 0;
    int n = 0, n_hs = 0;
    for (int i = 0; i < 6 * 512; ++i) {
      const Command<S> k = c.step(sine_sample<S>(i));
      const double t = i * kDt;
      if (t < 3 * kT) continue;
      const double e = std::abs(wrap(double(k.gait_phase) - t / kT));
      sum += e;
      ++n;
      const double f = t / kT - std::floor(t / kT);
      if (f > 0.005 && f < 0.03) {  // just after a heel strike (detected one sample after the load rises)
        after_hs = std::max(after_hs, e);
        ++n_hs;
      }
    }
    EXPECT_GT(n_hs, 0);
    return std::make_pair(sum / n, after_hs);
  };
  const auto [thigh_only, thigh_only_hs] = mean_error(false);
  const auto [aligned, aligned_hs] = mean_error(true);
  EXPECT_NEAR(thigh_only, 0.08, 0.01);  // without a load cell the bias stays
  EXPECT_GT(thigh_only_hs, 0.07);
  EXPECT_LT(aligned, 0.5 * thigh_only);  // the load cell's events pull the phase back
  EXPECT_LT(aligned_hs, 0.02);
}

TYPED_TEST(Typed, ConfigureRejectsImpossibleParametersNamingTheField) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  struct Case {
    void (*mutate)(PhaseParams<S>&);
    const char* field;
  };
  static S g_nan;
  g_nan = nan;
  const Case cases[] = {
      {[](PhaseParams<S>& p) { p.portrait.thigh_center = g_nan; }, "portrait.thigh_center"},
      {[](PhaseParams<S>& p) { p.portrait.velocity_scale = S(0); }, "portrait.velocity_scale"},
      {[](PhaseParams<S>& p) { p.portrait.amplitude = S(-1); }, "portrait.amplitude"},
      {[](PhaseParams<S>& p) { p.portrait.velocity_cutoff = S(0); }, "portrait.velocity_cutoff"},
      {[](PhaseParams<S>& p) { p.observer.period_min = S(3); }, "observer.period_range"},
      {[](PhaseParams<S>& p) { p.observer.period_prior = S(2.5); }, "observer.period_prior"},
      {[](PhaseParams<S>& p) { p.observer.period_prior_sd = S(0); }, "observer.period_prior_sd"},
      {[](PhaseParams<S>& p) { p.observer.rate_noise = S(-1); }, "observer.rate_noise"},
      {[](PhaseParams<S>& p) { p.observer.correlation_time = S(0); }, "observer.correlation_time"},
      {[](PhaseParams<S>& p) { p.observer.gate = g_nan; }, "observer.gate"},
      {[](PhaseParams<S>& p) { p.observer.output_rate_max = S(1); }, "observer.output_rate_max"},
      {[](PhaseParams<S>& p) { p.observer.offset.harmonics = 9; }, "observer.offset"},
      {[](PhaseParams<S>& p) {
         p.observer.variance.harmonics = 1;
         p.observer.variance.coef[2] = g_nan;
       },
       "observer.variance"},
      {[](PhaseParams<S>& p) { p.observer.variance_floor = S(0); }, "observer.variance_floor"},
      {[](PhaseParams<S>& p) { p.load.detector.off_delta = S(60); }, "heel_strike.off_delta"},
      {[](PhaseParams<S>& p) { p.load.heel_strike_phase = S(0.7); }, "load_cell.heel_strike_phase"},
      {[](PhaseParams<S>& p) { p.load.heel_strike_sd = S(0); }, "load_cell.heel_strike_sd"},
      {[](PhaseParams<S>& p) { p.load.toe_off_phase = S(1); }, "load_cell.toe_off_phase"},
      {[](PhaseParams<S>& p) { p.load.toe_off_sd = g_nan; }, "load_cell.toe_off_sd"},
      {[](PhaseParams<S>& p) { p.load.missing_cycles = S(0.5); }, "load_cell.missing_cycles"},
      {[](PhaseParams<S>& p) { p.knee.term[2].harmonics = -1; }, "knee.coef"},
      {[](PhaseParams<S>& p) { p.knee.term[1].harmonics = 2; }, "knee.coef"},
      {[](PhaseParams<S>& p) { p.knee.x_max = p.knee.x_min; }, "knee.thigh_range"},
      {[](PhaseParams<S>& p) { p.knee.y_min = g_nan; }, "knee.velocity_range"},
      {[](PhaseParams<S>& p) { p.control_rate = S(0); }, "control_rate"},
      {[](PhaseParams<S>& p) { p.walk_off = p.walk_on; }, "walking.radius"},
      {[](PhaseParams<S>& p) { p.walk_time_constant = S(0); }, "walking.time_constant"},
      {[](PhaseParams<S>& p) { p.thigh_max = p.thigh_min; }, "limits.thigh"},
      {[](PhaseParams<S>& p) { p.thigh_rate_max = S(0); }, "limits.thigh_rate_max"},
      {[](PhaseParams<S>& p) { p.max_dt = S(0); }, "limits.max_dt"},
      {[](PhaseParams<S>& p) { p.ref_min = p.ref_max; }, "limits.knee_reference"},
      {[](PhaseParams<S>& p) { p.hold_time = S(-1); }, "safe.hold_time"},
      {[](PhaseParams<S>& p) { p.safe_angle = S(3); }, "safe.angle"},
      {[](PhaseParams<S>& p) { p.blend_time = S(0); }, "safe.blend_time"},
      {[](PhaseParams<S>& p) { p.joint.torque_limit = S(0); }, "torque_limit"},
  };
  for (const Case& k : cases) {
    PhaseParams<S> p;
    k.mutate(p);
    const Status st = p.configure();
    ASSERT_FALSE(st.ok()) << k.field;
    EXPECT_EQ(std::string(st.error).rfind(k.field, 0), 0u) << st.error;
  }
  PhaseParams<S> ok;
  EXPECT_TRUE(ok.configure().ok());
  EXPECT_NEAR(double(ok.rate_prior), 1.0, 1e-6);
}

// Runs `n` samples of the synthetic gait from sample `from`, replacing each by `edit(i, sample)`.
template <typename S, typename Edit>
std::vector<Command<S>> run(PhaseController<S>& c, int from, int n, Edit edit) {
  std::vector<Command<S>> out;
  for (int i = from; i < from + n; ++i) {
    Sample<S> s = sine_sample<S>(i);
    edit(i, s);
    out.push_back(c.step(s));
  }
  return out;
}

std::uint32_t any_bits(const auto& cmds) {
  std::uint32_t b = 0;
  for (const auto& k : cmds) b |= k.faults;
  return b;
}

TYPED_TEST(Typed, NonFiniteOutOfRangeAndJumpingThighAreFaultsThenTheSafeReference) {
  using S = TypeParam;
  const PhaseParams<S> p = sine_params<S>(true);
  for (int kind = 0; kind < 3; ++kind) {
    PhaseController<S> c(p);
    const auto warm = run(c, 0, 1024, [](int, Sample<S>&) {});
    ASSERT_EQ(est(warm.back()), 0u);
    const std::uint32_t want[3] = {kFaultNonFiniteInput, kFaultInputOutOfRange, kFaultHipJump};
    // a short dropout (29 ms < hold_time): faults, the reference continues on the held thigh
    auto bad = [kind](int, Sample<S>& s) {
      if (kind == 0) s.thigh_angle = std::numeric_limits<S>::quiet_NaN();
      if (kind == 1) s.thigh_angle = S(d2r(120));
      if (kind == 2) s.thigh_angle += S(d2r(40));  // a 40 deg step (faster than 1000 deg/s)
    };
    const auto shortd = run(c, 1024, 15, bad);
    for (const auto& k : shortd) {
      EXPECT_NE(k.faults & want[kind], 0u) << kind;
      EXPECT_EQ(k.faults & kFaultSafeState, 0u) << kind;
      EXPECT_TRUE(std::isfinite(double(k.ref_angle)));
    }
    if (kind == 2) continue;  // a sustained +40 deg offset is accepted once time allows it (below)
    // a long dropout: the safe state ramps in after hold_time and holds the safe angle
    const auto longd = run(c, 1039, 512, bad);
    EXPECT_NE(longd.back().faults & kFaultSafeState, 0u);
    EXPECT_NEAR(double(longd.back().ref_angle), double(p.safe_angle), 1e-6);
    // recovery: the estimate blends back in
    const auto back = run(c, 1551, 1024, [](int, Sample<S>&) {});
    EXPECT_EQ(est(back.back()), 0u) << std::hex << back.back().faults;
    EXPECT_NEAR(double(back.back().ref_angle), d2r(30 + 20 * std::cos(2 * kPiD * 2574 * kDt)), d2r(1.5));
  }
  // a genuine step of the thigh is accepted once thigh_rate_max allows it (40 ms for 40 deg)
  PhaseController<S> c(p);
  (void)run(c, 0, 1024, [](int, Sample<S>&) {});
  const auto step = run(c, 1024, 100, [](int, Sample<S>& s) { s.thigh_angle += S(d2r(40)); });
  EXPECT_NE(step.front().faults & kFaultHipJump, 0u);
  EXPECT_EQ(step.back().faults & kFaultHipJump, 0u);
}

TYPED_TEST(Typed, BadTimestampsHoldTheReferenceOrAreStale) {
  using S = TypeParam;
  const PhaseParams<S> p = sine_params<S>(true);
  PhaseController<S> c(p);
  const auto warm = run(c, 0, 800, [](int, Sample<S>&) {});
  Sample<S> s = sine_sample<S>(799);  // the same time again
  s.seq = 800;
  const Command<S> rep = c.step(s);
  EXPECT_NE(rep.faults & kFaultTimeNonMonotonic, 0u);
  EXPECT_EQ(double(rep.ref_angle), double(warm.back().ref_angle));
  EXPECT_EQ(double(rep.ref_velocity), 0.0);
  s.t = std::numeric_limits<S>::quiet_NaN();
  EXPECT_NE(c.step(s).faults & kFaultNonFiniteInput, 0u);
  Sample<S> late = sine_sample<S>(900);  // 100 samples (0.2 s) missing
  late.seq = 801;
  const Command<S> k = c.step(late);
  EXPECT_NE(k.faults & kFaultStaleInput, 0u);
  EXPECT_TRUE(std::isfinite(double(k.ref_angle)));
  Sample<S> gap = sine_sample<S>(901);  // sequence number jumps
  gap.seq = 905;
  EXPECT_NE(c.step(gap).faults & kFaultStaleInput, 0u);
  const auto after = run(c, 902, 512, [](int, Sample<S>&) {});
  EXPECT_EQ(est(after.back()), 0u);
}

TYPED_TEST(Typed, MissingHeelStrikesAreRaisedOncePerCycleAndThePhaseRunsOnTheThigh) {
  using S = TypeParam;
  const PhaseParams<S> p = sine_params<S>(true);
  PhaseController<S> c(p);
  const auto cmds = run(c, 0, 6 * 512, [](int i, Sample<S>& s) { s.load_fz = S(1.5 * std::sin(0.7 * i)); });
  int raised = 0;
  double err = 0;
  for (std::size_t i = 0; i < cmds.size(); ++i) {
    if (cmds[i].faults & kFaultHeelStrikeMissing) ++raised;
    if (i > 512) err = std::max(err, std::abs(wrap(double(cmds[i].gait_phase) - double(i) * kDt / kT)));
  }
  EXPECT_GE(raised, 3);  // after 2 cycles, then once per further cycle: 3 or 4 in 6 s
  EXPECT_LE(raised, 4);
  EXPECT_LT(err, 0.01);
}

TYPED_TEST(Typed, ImplausiblePhaseRateIsBoundedToThePeriodRange) {
  using S = TypeParam;
  const PhaseParams<S> p = sine_params<S>(false);  // accepted periods 0.6..2 s
  PhaseController<S> c(p);
  bool flagged = false;
  for (int i = 0; i < 3 * 512; ++i) {
    const Command<S> k = c.step(sine_sample<S>(i, 0.3));  // a 0.3 s "stride"
    flagged = flagged || (k.faults & kFaultPeriodOutOfRange);
    EXPECT_GE(double(k.period), 0.6 - 1e-4);
    EXPECT_TRUE(std::isfinite(double(k.ref_angle)));
  }
  EXPECT_TRUE(flagged);
}

TYPED_TEST(Typed, StandingStillIsNotReadyAndHoldsTheSafeAngle) {
  using S = TypeParam;
  const PhaseParams<S> p = sine_params<S>(true);
  PhaseController<S> c(p);
  (void)run(c, 0, 1024, [](int, Sample<S>&) {});
  // the thigh stops at 8 deg (a small portrait radius: 3 of 20 deg), the foot loaded
  const auto stand = run(c, 1024, 1024, [](int i, Sample<S>& s) {
    s.thigh_angle = S(d2r(8.0 + 0.01 * std::sin(0.3 * i)));
    s.load_fz = S(700 + 1.5 * std::sin(0.7 * i));
  });
  EXPECT_NE(stand.back().faults & kFaultNotReady, 0u);
  EXPECT_NEAR(double(stand.back().ref_angle), double(p.safe_angle), 1e-6);
  const auto walk = run(c, 2048, 1024, [](int, Sample<S>&) {});
  EXPECT_EQ(est(walk.back()), 0u);
}

TYPED_TEST(Typed, ReferenceIsClampedToTheJointRange) {
  using S = TypeParam;
  PhaseParams<S> p = sine_params<S>(false);
  p.knee.term[0].coef[0] = S(d2r(90));
  p.knee.term[0].coef[1] = S(d2r(40));  // 50..130 deg: above the 100 deg limit half the time
  ASSERT_TRUE(p.configure().ok());
  PhaseController<S> c(p);
  bool limited = false;
  for (int i = 0; i < 1024; ++i) {
    const Command<S> k = c.step(sine_sample<S>(i));
    limited = limited || (k.faults & kFaultReferenceLimited);
    EXPECT_LE(double(k.ref_angle), double(p.ref_max) + 1e-6);
  }
  EXPECT_TRUE(limited);
}

// Under adversarial input (NaN, out-of-range and jumping thigh, glitching load and time, standing)
// every reference stays finite, inside the joint range, and never jumps: no step changes it by more
// than ref_rate_max dt, and the torque stays within its limit.
TYPED_TEST(Typed, AdversarialInputKeepsTheReferenceBoundedAndContinuous) {
  using S = TypeParam;
  PhaseParams<S> p = sine_params<S>(true);
  p.knee.term[1].coef[0] = S(0.8);  // thigh terms too, so that the bound covers them
  p.knee.term[2].coef[1] = S(-0.3);
  ASSERT_TRUE(p.configure().ok());
  // the slew limit over the time since the last accepted sample (a rejected time holds the reference)
  const double rate = double(p.ref_rate_max), max_dt = double(p.max_dt);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0, 1);
  PhaseController<S> c(p);
  double prev = double(p.safe_angle), t_valid = -1;
  int faulty = 0;
  for (int i = 0; i < 40000; ++i) {
    Sample<S> s = sine_sample<S>(i);
    const double r = u(rng);
    if (r < 0.01) s.thigh_angle = std::numeric_limits<S>::quiet_NaN();
    else if (r < 0.02) s.thigh_angle = S(d2r(200));
    else if (r < 0.03) s.thigh_angle += S(d2r(30 * (u(rng) - 0.5)));
    else if (r < 0.04) s.load_fz = std::numeric_limits<S>::quiet_NaN();
    else if (r < 0.05) s.load_fz = S(1e6);
    else if (r < 0.055) s.t -= S(0.01);
    else if (r < 0.06) s.seq += 7u;
    if (i >= 15000 && i < 17000) s.thigh_angle = S(d2r(kCenter));  // standing still
    const Command<S> k = c.step(s);
    if (k.faults) ++faulty;
    const bool accepted = !(k.faults & (kFaultTimeNonMonotonic | kFaultNonFiniteInput)) || double(s.t) > t_valid;
    const double span = t_valid < 0 ? 0 : std::min(max_dt, std::max(0.0, double(s.t) - t_valid));
    const double bound = rate * span * (1 + 1e-5) + 1e-6;
    if (accepted && double(s.t) > t_valid) t_valid = double(s.t);
    ASSERT_TRUE(std::isfinite(double(k.ref_angle)) && std::isfinite(double(k.ref_velocity)) && std::isfinite(double(k.torque))) << i;
    ASSERT_GE(double(k.ref_angle), double(p.ref_min) - 1e-6) << i;
    ASSERT_LE(double(k.ref_angle), double(p.ref_max) + 1e-6) << i;
    ASSERT_LE(std::abs(double(k.ref_angle) - prev), bound) << "step " << i << " bound " << bound << " faults " << std::hex << k.faults;
    ASSERT_LE(std::abs(double(k.torque)), double(p.joint.torque_limit) + 1e-6) << i;
    prev = double(k.ref_angle);
  }
  EXPECT_GT(faulty, 1000);
}

TYPED_TEST(Typed, StepDoesNotAllocateAndResetIsDeterministic) {
  using S = TypeParam;
  const PhaseParams<S> p = sine_params<S>(true);
  PhaseController<S> ctl(p);
  Controller<S>& base = ctl;
  PhaseState<S> s;
  phase_reset(p, s);
  std::vector<Command<S>> first(2048);
  {
    test::AllocationCounter guard;
    for (int i = 0; i < 2048; ++i) {
      first[static_cast<std::size_t>(i)] = base.step(sine_sample<S>(i));
      const Command<S> d = phase_step(p, s, sine_sample<S>(i));
      ASSERT_EQ(double(d.ref_angle), double(first[static_cast<std::size_t>(i)].ref_angle));
    }
    EXPECT_EQ(guard.count(), 0u);
  }
  base.reset();
  for (int i = 0; i < 2048; ++i) {
    const Command<S> k = base.step(sine_sample<S>(i));
    ASSERT_EQ(double(k.ref_angle), double(first[static_cast<std::size_t>(i)].ref_angle)) << i;
    ASSERT_EQ(k.faults, first[static_cast<std::size_t>(i)].faults) << i;
  }
  EXPECT_STREQ(base.name(), "phase");
  EXPECT_EQ(base.counters().steps, 2048u);
}

TEST(PhaseScalars, FloatFollowsDouble) {
  const PhaseParams<float> pf = sine_params<float>(true);
  const PhaseParams<double> pd = sine_params<double>(true);
  PhaseController<float> cf(pf);
  PhaseController<double> cd(pd);
  double max_ref = 0, max_phase = 0;
  for (int i = 0; i < 5 * 512; ++i) {
    const Command<float> a = cf.step(sine_sample<float>(i, 1.1, true, 0.3));
    const Command<double> b = cd.step(sine_sample<double>(i, 1.1, true, 0.3));
    ASSERT_EQ(a.faults, b.faults) << i;
    max_ref = std::max(max_ref, std::abs(double(a.ref_angle) - b.ref_angle));
    max_phase = std::max(max_phase, std::abs(wrap(double(a.gait_phase) - b.gait_phase)));
  }
  EXPECT_LT(max_ref, d2r(0.01));
  EXPECT_LT(max_phase, 1e-4);
}

}  // namespace
}  // namespace tandem
