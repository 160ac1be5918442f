#include "tandem/fit/gait.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "tandem/fit/signal.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/opensim.hpp"
#include "test_util.hpp"

namespace tandem::fit {
namespace {

using io::Joint;
using io::Quantity;
using io::Side;
using test::repo_path;

constexpr double kPi = 3.14159265358979323846;
constexpr double kD2R = kPi / 180.0;

Eigen::VectorXd sine(const Eigen::VectorXd& t, double f, double a = 1.0) { return (a * (2 * kPi * f * t.array()).sin()).matrix(); }

/// Amplitude of y over the middle half of the record (away from end effects).
double mid_amplitude(const Eigen::VectorXd& y) {
  const Eigen::Index n = y.size();
  return y.segment(n / 4, n / 2).cwiseAbs().maxCoeff();
}

TEST(GaitResample, InterpolationIsExactOnLinesAndRefusesExtrapolation) {
  const Eigen::VectorXd t = (Eigen::VectorXd(4) << 0.0, 0.1, 0.3, 0.6).finished();
  const Eigen::VectorXd x = (3.0 * t.array() - 1.0).matrix();
  const Eigen::VectorXd q = (Eigen::VectorXd(3) << 0.05, 0.3, 0.45).finished();
  const Eigen::VectorXd y = interpolate(t, x, q);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(y(k), 3.0 * q(k) - 1.0, 1e-12);
  EXPECT_THROW(interpolate(t, x, (Eigen::VectorXd(1) << 0.61).finished()), std::invalid_argument);
  const Eigen::VectorXd g = uniform_grid(0.14, 0.66, 100);
  EXPECT_EQ(g.size(), 53);
  EXPECT_NEAR(g(52), 0.66, 1e-12);
}

TEST(GaitResample, GrfAt1000HzToTheIkRateKeepsTheForceCurve) {
  const std::string d = repo_path("data/schreiber2019_subset/");
  const io::Trial grf = io::read_opensim(d + "2014001_C4_05_grf.mot", io::load_column_map(d + "2014001_C4_05_grf_map.json"));
  const io::Trial r = resample(grf, {100.0, true});
  EXPECT_EQ(r.time.size(), 157);  // 0 .. 1.56 s
  EXPECT_NEAR(r.rate(), 100.0, 1e-9);
  const Eigen::VectorXd& fl = grf.get(Joint::kGrf, Side::kLeft, Quantity::kForce).values;
  const Eigen::VectorXd& rl = r.get(Joint::kGrf, Side::kLeft, Quantity::kForce).values;
  // The resampled curve follows the original (sampled at the same instants) within 3 % of its peak;
  // the 40 Hz anti-alias filter only smooths the impact transient.
  const Eigen::VectorXd orig_at = interpolate(grf.time, fl, r.time);
  EXPECT_LT((rl - orig_at).cwiseAbs().maxCoeff(), 0.03 * fl.maxCoeff());
  EXPECT_NEAR(rl.maxCoeff(), fl.maxCoeff(), 0.03 * fl.maxCoeff());
}

TEST(GaitFilter, ButterworthFiltfiltGainIsHalfAtCutoffAndHasNoPhase) {
  const double fs = 1000, fc = 20;
  const Eigen::VectorXd t = uniform_grid(0, 4, fs);
  for (double f : {2.0, 10.0, 20.0, 40.0}) {
    const double ratio = std::tan(kPi * f / fs) / std::tan(kPi * fc / fs);
    const double expected = 1.0 / (1.0 + std::pow(ratio, 4));
    const Eigen::VectorXd y = lowpass(sine(t, f), fs, fc);
    EXPECT_NEAR(mid_amplitude(y), expected, 0.005) << f << " Hz";
    // zero phase: the output is the input scaled, sample by sample, in the middle of the record
    const Eigen::Index n = t.size();
    EXPECT_LT((y.segment(n / 4, n / 2) - expected * sine(t, f).segment(n / 4, n / 2)).cwiseAbs().maxCoeff(), 0.006) << f;
  }
  EXPECT_NEAR(1.0 / (1.0 + 1.0), 0.5, 0);  // at fc the ratio is 1: -6 dB
  // a constant and a ramp pass unchanged (steady-state start, point-reflected ends)
  const Eigen::VectorXd ramp = (2.0 * t.array() + 5.0).matrix();
  EXPECT_LT((lowpass(ramp, fs, fc) - ramp).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_THROW(lowpass(ramp, fs, 600), std::invalid_argument);
}

TEST(GaitVelocity, CentralDifferenceGainIsSincAndFilteredVelocityIsAccurate) {
  const double fs = 100;
  const Eigen::VectorXd t = uniform_grid(0, 10, fs);
  // 12.5 Hz = 25 % of Nyquist: (x[i+1]-x[i-1])/(2 dt) has gain sin(w dt)/(w dt) = 0.9003
  const double f = 12.5, w = 2 * kPi * f;
  const Eigen::VectorXd v = angular_velocity(t, sine(t, f), 0);
  EXPECT_NEAR(mid_amplitude(v) / w, std::sin(w / fs) / (w / fs), 1e-3);
  // a 1 Hz gait-like angle, 10 Hz filter: within 0.5 % of the analytic velocity
  const Eigen::VectorXd a = sine(t, 1.0, 0.5);
  const Eigen::VectorXd va = angular_velocity(t, a, 10);
  const Eigen::VectorXd exact = (0.5 * 2 * kPi * (2 * kPi * t.array()).cos()).matrix();
  const Eigen::Index n = t.size();
  EXPECT_LT((va - exact).segment(10, n - 20).cwiseAbs().maxCoeff(), 0.005 * 0.5 * 2 * kPi);
  // filtering removes sensor noise that plain differencing amplifies
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0, 0.2 * kD2R);
  Eigen::VectorXd noisy = a;
  for (Eigen::Index i = 0; i < n; ++i) noisy(i) += nd(rng);
  const double raw_err = rmse(angular_velocity(t, noisy, 0), exact);
  const double filt_err = rmse(angular_velocity(t, noisy, 6), exact);
  EXPECT_LT(filt_err, 0.3 * raw_err);
}

TEST(GaitVelocity, AddVelocitiesToATrial) {
  const io::Trial src = io::read_opensim(repo_path("data/schreiber2019_subset/2014001_C4_05_ik.mot"), io::opensim_ik_map(+1));
  io::Trial t = src;
  EXPECT_EQ(add_velocities(t, 0), 7);
  EXPECT_EQ(add_velocities(t, 0), 0);
  const auto& v = t.get(Joint::kKnee, Side::kRight, Quantity::kVelocity).values;
  EXPECT_EQ(v, derivative(t.time, t.get(Joint::kKnee, Side::kRight).values));
}

TEST(GaitVelocityShared, DifferentiatedLauflaborAnglesMatchItsRecordedVelocities) {
  TANDEM_REQUIRE_SHARED(p, "lauflabor_walk_1p5ms/walk_1p5ms_400hz.csv");
  const io::ColumnMap m = io::parse_column_map(R"({"time": {"column": "time_s"}, "columns": {
      "knee_flexion_r_deg": {"joint": "knee", "side": "right", "unit": "deg", "sign": 1},
      "knee_flexion_vel_r_degps": {"joint": "knee", "side": "right", "quantity": "velocity", "unit": "deg/s", "sign": 1},
      "hip_flexion_r_deg": {"joint": "hip", "side": "right", "unit": "deg", "sign": 1},
      "hip_flexion_vel_r_degps": {"joint": "hip", "side": "right", "quantity": "velocity", "unit": "deg/s", "sign": 1}}})",
                                               "lauflabor map");
  const io::Trial t = io::read_csv(p, m);
  for (Joint j : {Joint::kHip, Joint::kKnee}) {
    const Eigen::VectorXd mine = angular_velocity(t.time, t.get(j, Side::kRight).values, 15);
    const Eigen::VectorXd theirs = t.get(j, Side::kRight, Quantity::kVelocity).values;
    EXPECT_GT(correlation(mine, theirs), 0.98) << to_string(j);
    EXPECT_LT(rmse(mine, theirs), 0.1 * (theirs.maxCoeff() - theirs.minCoeff())) << to_string(j);
  }
}

// ---- events ---------------------------------------------------------------------------------

TEST(GaitEvents, HysteresisFindsKnownContactsAndIgnoresChatterAndSpikes) {
  const double fs = 1000, T = 0.6, peak = 800;
  const Eigen::VectorXd t = uniform_grid(0, 3.2, fs);
  Eigen::VectorXd fz = Eigen::VectorXd::Zero(t.size());
  const double starts[3] = {0.2, 1.2, 2.2};
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    for (double s : starts)
      if (t(i) >= s && t(i) <= s + T) fz(i) = peak * std::sin(kPi * (t(i) - s) / T);
    // swing: chatter across the 30 N off threshold (would double-count with one threshold) and a 100 N bump
    if (t(i) > 0.9 && t(i) < 1.1) fz(i) += 35 + 10 * std::sin(2 * kPi * 60 * t(i));
    if (t(i) > 1.95 && t(i) < 2.0) fz(i) += 100;
  }
  ContactParams p;  // on 150 N, off 30 N
  const auto ev = detect_contacts(t, fz, Side::kLeft, p);
  ASSERT_EQ(ev.size(), 6u);
  const double dt_cross = T / kPi * std::asin(30.0 / peak);  // the half-sine reaches 30 N after this
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(ev[static_cast<std::size_t>(2 * k)].label, io::kFootStrike);
    EXPECT_EQ(ev[static_cast<std::size_t>(2 * k + 1)].label, io::kFootOff);
    EXPECT_EQ(ev[static_cast<std::size_t>(2 * k)].side, Side::kLeft);
    const double hs = starts[k] + dt_cross, to = starts[k] + T - dt_cross;
    // the chatter before the second contact lifts the force above 30 N early: only that strike moves
    if (k != 1) {
      EXPECT_NEAR(ev[static_cast<std::size_t>(2 * k)].time, hs, 2e-4) << k;
    }
    EXPECT_NEAR(ev[static_cast<std::size_t>(2 * k + 1)].time, to, 2e-4) << k;
  }
  // a single 20 N threshold double-counts (the README's warning): on == off + tiny
  ContactParams single;
  single.on_n = 20.001;
  single.off_n = 20;
  single.min_contact_s = 0;
  single.min_swing_s = 0;
  EXPECT_GT(detect_contacts(t, fz, Side::kLeft, single).size(), 6u);
  // a contact in progress at the start gives a toe off only
  const auto cut = detect_contacts(t.segment(400, t.size() - 400).eval(), fz.segment(400, t.size() - 400).eval(), Side::kRight, p);
  ASSERT_FALSE(cut.empty());
  EXPECT_EQ(cut[0].label, io::kFootOff);
  ContactParams bad;
  bad.on_n = 10;
  EXPECT_THROW(detect_contacts(t, fz, Side::kLeft, bad), std::invalid_argument);
}

TEST(GaitEvents, SchreiberGrfEventsAgreeWithTheC3dEvents) {
  const std::string d = repo_path("data/schreiber2019_subset/");
  const io::Trial grf = io::read_opensim(d + "2014001_C4_05_grf.mot", io::load_column_map(d + "2014001_C4_05_grf_map.json"));
  ContactParams p;
  p.on_n = 50;
  p.off_n = 20;  // clean force-plate signal: low thresholds
  const auto ev = events_from_grf(grf, p);
  ASSERT_EQ(ev.size(), 4u);  // one contact per plate, each fully on the plate
  const io::C3dFile f = io::read_c3d(d + "2014001_C4_05.c3d");
  io::Trial c3d;
  c3d.events = f.events;
  // this data set numbers its strikes; the renaming is explicit
  io::rename_events(c3d, {{"Foot Strike1", io::kFootStrike}, {"Foot Strike2", io::kFootStrike}});
  for (const auto& e : ev) {
    double best = 1e9;
    for (const auto& c : c3d.events)
      if (c.side == e.side && c.label == e.label) best = std::min(best, std::fabs(c.time - e.time));
    EXPECT_LT(best, 0.025) << e.label << " " << to_string(e.side) << " at " << e.time;
  }
  // and the C3D's own analog force (plate 1, Fz1 at 1500 Hz) has the same peak as the .mot's plate 1
  int fz1 = -1;
  for (std::size_t k = 0; k < f.analog_labels.size(); ++k)
    if (f.analog_labels[k] == "Fz1") fz1 = static_cast<int>(k);
  ASSERT_GE(fz1, 0);
  const double c3d_peak = f.analog.col(fz1).cwiseAbs().maxCoeff();
  const double mot_peak = grf.get(Joint::kGrf, Side::kLeft, Quantity::kForce).values.maxCoeff();  // plate 1 = left here
  EXPECT_NEAR(c3d_peak, mot_peak, 0.03 * mot_peak);
}

TEST(GaitEventsShared, FukuchiTreadmillStrideTimesMatchTheReadme) {
  TANDEM_REQUIRE_SHARED(dir, "fukuchi2018_wbds04_treadmill_grf");
  const io::ColumnMap m = io::parse_column_map(R"({"time": {"column": "Time", "unit": "frame", "rate": 300},
      "columns": {"Fy1": {"joint": "grf", "side": "left", "unit": "N", "sign": 1},
                  "Fy2": {"joint": "grf", "side": "right", "unit": "N", "sign": 1}}})", "fukuchi map");
  // README: hysteresis on 150 N / off 30 N with light smoothing; median stride 1.013, 0.953, 0.908, 0.883 s
  const std::pair<const char*, double> files[] = {{"T05", 1.013}, {"T06", 0.953}, {"T07", 0.908}, {"T08", 0.883}};
  for (const auto& [name, median] : files) {
    const io::Trial t = io::read_csv(dir + "/WBDS04walk" + name + "grf.txt", m);
    ContactParams cp;
    cp.smooth_hz = 20;
    const auto ev = events_from_grf(t, cp);
    for (Side s : {Side::kLeft, Side::kRight}) {
      std::vector<std::string> rejected;
      const auto cycles = gait_cycles(ev, s, {}, &rejected);
      EXPECT_GE(cycles.size(), 27u) << name;  // 30 s of walking
      EXPECT_LE(cycles.size(), 35u) << name;
      EXPECT_TRUE(rejected.empty()) << name << ": " << rejected.front();
      std::vector<double> d;
      for (const auto& c : cycles) d.push_back(c.duration());
      std::sort(d.begin(), d.end());
      EXPECT_NEAR(d[d.size() / 2], median, 0.01) << name << " " << to_string(s);
    }
  }
}

// ---- cycles and normalisation ---------------------------------------------------------------

TEST(GaitCycles, PlugInGaitCyclesFromTheFileEventsNormalisedTo101Points) {
  const io::Trial t = io::read_c3d_trial(repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"), io::plugin_gait_map("V"));
  std::vector<std::string> rejected;
  for (Side s : {Side::kLeft, Side::kRight}) {
    const auto cycles = gait_cycles(t.events, s, {}, &rejected);
    ASSERT_GE(cycles.size(), 1u) << to_string(s);
    for (const auto& c : cycles) {
      EXPECT_GT(c.duration(), 0.9);
      EXPECT_LT(c.duration(), 1.3);
      EXPECT_GT(c.stance(), 0.55);  // normal walking: stance about 60 % of the cycle
      EXPECT_LT(c.stance(), 0.68);
    }
    const Eigen::MatrixXd knee = normalise_cycles(t.time, t.get(Joint::kKnee, s).values, cycles);
    ASSERT_EQ(knee.cols(), 101);
    for (Eigen::Index k = 0; k < knee.rows(); ++k) {
      Eigen::Index at = 0;
      const double peak = knee.row(k).maxCoeff(&at);
      EXPECT_GE(at, 60) << "peak knee flexion in swing";
      EXPECT_LE(at, 80);
      EXPECT_GT(peak, 50 * kD2R);
      EXPECT_LT(peak, 75 * kD2R);
      // the 0 % sample is the angle at the heel strike itself
      EXPECT_NEAR(knee(k, 0), interpolate(t.time, t.get(Joint::kKnee, s).values, Eigen::VectorXd::Constant(1, cycles[static_cast<std::size_t>(k)].start))(0), 1e-12);
    }
  }
  EXPECT_TRUE(rejected.empty()) << rejected.front();
}

TEST(GaitCycles, ImplausibleCyclesAreRejectedWithAReason) {
  std::vector<io::Event> ev = {{0.0, Side::kLeft, io::kFootStrike}, {0.6, Side::kLeft, io::kFootOff},
                               {1.0, Side::kLeft, io::kFootStrike}, {1.1, Side::kLeft, io::kFootStrike},
                               {1.7, Side::kLeft, io::kFootOff},    {2.1, Side::kLeft, io::kFootStrike},
                               {6.0, Side::kLeft, io::kFootStrike}, {0.5, Side::kRight, io::kFootStrike}};
  std::vector<std::string> why;
  const auto c = gait_cycles(ev, Side::kLeft, {}, &why);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_DOUBLE_EQ(c[0].start, 0.0);
  EXPECT_DOUBLE_EQ(c[0].stance(), 0.6);
  EXPECT_DOUBLE_EQ(c[1].start, 1.1);
  ASSERT_EQ(why.size(), 2u);
  EXPECT_NE(why[0].find("shorter than 0.4 s"), std::string::npos) << why[0];
  EXPECT_NE(why[1].find("longer than 3 s"), std::string::npos) << why[1];
  const Eigen::VectorXd t = uniform_grid(0, 1.0, 100);
  GaitCycle outside{Side::kLeft, 0.5, 1.5, 1.0};
  EXPECT_THROW(normalise_cycle(t, t, outside), std::invalid_argument);
}

// ---- hip joint angle vs thigh inclination ---------------------------------------------------

TEST(GaitHipThigh, ThighIsHipPlusPelvisTiltInTheDocumentedSense) {
  // hand example: pelvis tilted 5 deg posteriorly (+), thigh vertical -> hip joint -5 deg (extended)
  const Eigen::VectorXd tilt = Eigen::VectorXd::Constant(1, 5 * kD2R);
  EXPECT_NEAR(hip_joint_from_thigh(Eigen::VectorXd::Zero(1), tilt)(0), -5 * kD2R, 1e-15);
  // OpenSim IK: thigh = hip_flexion + pelvis_tilt (both rotations about the same lateral axis)
  io::Trial t = io::read_opensim(repo_path("data/schreiber2019_subset/2014001_C4_05_ik.mot"), io::opensim_ik_map(+1));
  add_thigh_inclination(t, Side::kRight);
  const auto& th = t.get(Joint::kThigh, Side::kRight).values;
  EXPECT_NEAR(th(0), (29.07344442 - 3.32031588) * kD2R, 1e-12);
  EXPECT_LT((hip_joint_from_thigh(th, t.get(Joint::kPelvisTilt, Side::kNone).values) - t.get(Joint::kHip, Side::kRight).values)
                .cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_THROW(add_thigh_inclination(t, Side::kRight), io::DataError);  // already there
  // without a pelvis tilt channel: an error naming the file, never a silent hip-as-thigh
  io::Trial no_pelvis = io::read_c3d_trial(repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"), io::plugin_gait_map("V"));
  try {
    add_thigh_inclination(no_pelvis, Side::kLeft);
    ADD_FAILURE() << "no error";
  } catch (const io::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("PiG_Motion3_FF.c3d"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("pelvis tilt"), std::string::npos);
  }
  // Plug-in-Gait: pelvic tilt is anterior-positive, mapped with sign -1
  io::Trial pig = io::read_c3d_trial(repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"), io::plugin_gait_map("V", true));
  add_thigh_inclination(pig, Side::kLeft);
  const io::C3dFile f = io::read_c3d(repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"));
  const int hp = f.point_index("LHipAnglesV"), pp = f.point_index("LPelvisAnglesV");
  EXPECT_NEAR(pig.get(Joint::kThigh, Side::kLeft).values(10), (f.points(10, 3 * hp) - f.points(10, 3 * pp)) * kD2R, 1e-12);
}

}  // namespace
}  // namespace tandem::fit
