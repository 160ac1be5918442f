// The scenario library against the bundled recording's events and the documented speed-cadence model.
#include "tandem/sim/scenarios.hpp"

#include <cmath>
#include <map>

#include "tandem/eval/metrics.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/table.hpp"
#include "test_util.hpp"

namespace tandem::sim {
namespace {

const std::string kAngles = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");
const std::string kEvents = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv");

TEST(Scenarios, MeanCycleHasTheRecordedTimingAndShape) {
  const GaitCycle c = mean_cycle_from_csv(kAngles, kEvents, 'R');
  // Right heel strikes 7.31, 8.38, 9.46 s; right toe offs 7.97, 9.02 s (events CSV).
  EXPECT_EQ(c.cycles, 2);
  EXPECT_NEAR(c.period, (9.46 - 7.31) / 2, 1e-12);
  EXPECT_NEAR(c.stance_fraction, 0.5 * ((7.97 - 7.31) / 1.07 + (9.02 - 8.38) / 1.08), 1e-9);
  // The Fourier series reproduces the first recorded cycle of the right knee within a few degrees.
  const io::Table tb = io::read_table(kAngles);
  const Eigen::VectorXd t = tb.column("time_s"), k = tb.column("knee_flexion_r_deg") * (M_PI / 180);
  double se = 0;
  for (int i = 0; i < 50; ++i) {
    const double p = i / 50.0;
    const double d = c.value(3, p) - eval::interpolate(t, k, 7.31 + 1.07 * p);
    se += d * d;
  }
  EXPECT_LT(std::sqrt(se / 50) * 180 / M_PI, 3.0);
  // Eq. 11 stride from the right hip range (about -20..+20 deg, leg 0.92 m): 1.1..1.4 m, speed ~4 km/h.
  EXPECT_GT(c.stride(), 1.0);
  EXPECT_LT(c.stride(), 1.5);
}

TEST(Scenarios, RampRisesAndFallsAtTheGivenRateWithWalkRatioCadence) {
  const GaitCycle c = mean_cycle_from_csv(kAngles, kEvents, 'R');
  ScenarioOptions o;
  o.dt = 0.005;
  const Scenario s = scenario_speed_ramp(c, kmh2ms(4.5), kmh2ms(0.1), o);
  // 2 s pre-roll + 45 s up + 45 s down + 2 s standing
  EXPECT_NEAR(s.t(s.t.size() - 1), 94.0, 1e-9);
  const double v10 = eval::interpolate(s.t, s.speed, o.preroll + 10.0);
  EXPECT_NEAR(ms2kmh(v10), 1.0, 1e-9);  // 0.1 km/h per s
  EXPECT_NEAR(ms2kmh(s.speed.maxCoeff()), 4.5, 0.01);
  EXPECT_NEAR(s.speed(s.speed.size() - 1), 0.0, 1e-12);
  // constant walk ratio: T(v) = T_rec sqrt(v_rec / v) (while below period_max)
  const GaitScaling g(c);
  EXPECT_NEAR(g.period(c.speed()), c.period, 1e-9);
  EXPECT_NEAR(g.period(0.5 * c.speed()), std::min(g.period_max, c.period * std::sqrt(2.0)), 1e-9);
  EXPECT_NEAR(g.hip_factor(c.speed()), 1.0, 1e-9);
  // heel strikes of the prosthetic side near the maximum speed are one period apart
  std::vector<double> hs;
  for (const auto& e : s.events)
    if (e.side == 'R' && e.heel_strike && std::fabs(e.t - 47.0) < 6) hs.push_back(e.t);
  ASSERT_GE(hs.size(), 3u);
  const double dt_hs = hs[hs.size() / 2] - hs[hs.size() / 2 - 1];
  EXPECT_NEAR(dt_hs, g.period(eval::interpolate(s.t, s.speed, hs[hs.size() / 2])), 0.02);
}

TEST(Scenarios, StartStopStandsLoadedThenWalksThenStands) {
  const GaitCycle c = mean_cycle_from_csv(kAngles, kEvents, 'R');
  const Scenario s = scenario_start_stop(c, 3.0, 6, 3.0, ScenarioOptions{});
  const double bw_half = 0.5 * 75 * 9.81;
  EXPECT_NEAR(eval::interpolate(s.t, s.grf_y, 1.0), 0.0, 1e-12);       // pre-roll: off the ground
  EXPECT_NEAR(eval::interpolate(s.t, s.grf_y, 3.5), bw_half, 1e-9);    // standing
  EXPECT_NEAR(s.grf_y(s.grf_y.size() - 1), bw_half, 1e-9);             // standing after the stop
  EXPECT_NEAR(s.thigh(s.thigh.size() - 1), 0.0, 1e-12);
  int hs = 0;
  for (const auto& e : s.events) hs += e.side == 'R' && e.heel_strike;
  EXPECT_GE(hs, 5);
  EXPECT_LE(hs, 8);
  // a swing without load, a stance peak near 1.15 BW
  EXPECT_NEAR(s.grf_y.maxCoeff(), 1.25 * 75 * 9.81 * 0.92, 0.03 * 75 * 9.81);
}

TEST(Scenarios, RecordedTrialKeepsItsSamplesAndEvents) {
  const Scenario s = scenario_recorded(kAngles, kEvents, 'R', ScenarioOptions{});
  EXPECT_EQ(s.t.size(), 293 + 200);  // 100 Hz + 2 s pre-roll
  EXPECT_NEAR(s.walk_start, 2.0, 1e-9);
  EXPECT_EQ(s.events.size(), 12u);
  EXPECT_NEAR(s.events.front().t, 2.0 + 7.31 - 7.24, 1e-9);
  // right stance at 7.31..7.97 s (recording time): loaded in the middle, unloaded in swing (8.1 s)
  EXPECT_GT(eval::interpolate(s.t, s.grf_y, 2.0 + 7.64 - 7.24), 500);
  EXPECT_EQ(eval::interpolate(s.t, s.grf_y, 2.0 + 8.1 - 7.24), 0.0);
}

// A second method: the bundled C3D and the angle CSV exported from it are the same recording, so a
// scenario built from the C3D the way `tandem replay` reads it has the CSV scenario's knee, sound side
// and events; its thigh is the hip plus the C3D's pelvic tilt (0.1 +- 2.4 deg) and its load the force
// plates' instead of one synthesised from the events.
TEST(Scenarios, AnyRecordingPlaysLikeTheAngleCsvOfTheSameTrial) {
  auto res = [](const std::string& p) { return test::repo_path(p); };
  const Scenario a = make_scenario(kAngles, ScenarioOptions{}, res);
  const Scenario c = make_scenario(test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"), ScenarioOptions{}, res);
  ASSERT_EQ(c.t.size(), a.t.size());
  EXPECT_NEAR(c.walk_start, a.walk_start, 1e-9);
  EXPECT_EQ(c.prosthetic_side, 'R');
  double knee = 0, sound = 0, thigh = 0;
  for (Eigen::Index i = 0; i < a.t.size(); ++i) {
    knee = std::max(knee, std::abs(c.knee_recorded(i) - a.knee_recorded(i)));
    sound = std::max(sound, std::abs(c.human(i, 1) - a.human(i, 1)));
    thigh = std::max(thigh, std::abs(c.thigh(i) - a.thigh(i)));
  }
  const double deg = M_PI / 180;
  EXPECT_LT(knee, 0.01 * deg);
  EXPECT_LT(sound, 0.01 * deg);
  EXPECT_GT(thigh, 0.5 * deg) << "the pelvic tilt is added";
  EXPECT_LT(thigh, 10 * deg);
  int hs = 0;
  for (const auto& e : c.events) hs += e.heel_strike;
  int hs_csv = 0;
  for (const auto& e : a.events) hs_csv += e.heel_strike;
  EXPECT_EQ(hs, hs_csv);
  EXPECT_GT(c.grf_y.maxCoeff(), 400) << "the force plates' load";
  // a marker-only C3D (Schreiber 2019: no angle points) and an OpenSim IK file play too
  const Scenario m = make_scenario(test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d"), ScenarioOptions{}, res);
  EXPECT_GT(m.t.size(), 200);
  EXPECT_GT(m.knee_recorded.maxCoeff(), 50 * deg);
  const Scenario k = make_scenario(test::repo_path("data/schreiber2019_subset/2014001_C4_05_ik.mot"), ScenarioOptions{}, res);
  EXPECT_GT(k.t.size(), 200);
}

TEST(Scenarios, StanceLoadShape) {
  const double bw = 75 * 9.81;
  EXPECT_DOUBLE_EQ(stance_load(0.0, 75), 0.0);
  EXPECT_NEAR(stance_load(0.5, 75), 1.25 * 0.7 * bw, 1e-9);
  EXPECT_NEAR(stance_load(1.0, 75), 0.0, 1e-9);
  EXPECT_EQ(stance_load(1.5, 75), 0.0);
}

TEST(Scenarios, UnknownNamesAndMissingFilesAreClearErrors) {
  auto res = [](const std::string& p) { return test::repo_path(p); };
  try {
    make_scenario("sprint", ScenarioOptions{}, res);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("steady"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_scenario("/nonexistent_angles.csv", ScenarioOptions{}, res), io::DataError);
  ScenarioOptions bad;
  bad.dt = 0;
  EXPECT_THROW(make_scenario("steady", bad, res), std::invalid_argument);
  EXPECT_EQ(make_scenario(kAngles, ScenarioOptions{}, res).t.size(), 493);
}

}  // namespace
}  // namespace tandem::sim

namespace tandem::sim {
namespace {

// Optional (shared data, not bundled): the knee-excursion exponent of the generated scenarios against
// Moissenet et al. 2019's speed regression (15 Froude speeds): knee range ratio = hip range ratio^0.5.
TEST(Scenarios, KneeExponentMatchesTheMoissenetSpeedPatterns) {
  TANDEM_REQUIRE_SHARED(csv, "moissenet2019_speed_patterns/speed_patterns.csv");
  const io::Table tb = io::read_table(csv);
  const Eigen::VectorXd fr = tb.column("froude_speed"), hip = tb.column("hip_flexion_r_deg"),
                        knee = tb.column("knee_flexion_r_deg");
  std::map<double, std::pair<double, double>> hmin, kmin;  // speed -> (min, max)
  for (Eigen::Index i = 0; i < fr.size(); ++i) {
    auto& h = hmin.try_emplace(fr(i), hip(i), hip(i)).first->second;
    auto& k = kmin.try_emplace(fr(i), knee(i), knee(i)).first->second;
    h = {std::min(h.first, hip(i)), std::max(h.second, hip(i))};
    k = {std::min(k.first, knee(i)), std::max(k.second, knee(i))};
  }
  ASSERT_EQ(hmin.size(), 15u);
  const double h0 = hmin.at(0.4).second - hmin.at(0.4).first, k0 = kmin.at(0.4).second - kmin.at(0.4).first;
  const GaitScaling g;
  for (const auto& [f, h] : hmin) {
    const double hr = (h.second - h.first) / h0, kr = (kmin.at(f).second - kmin.at(f).first) / k0;
    EXPECT_NEAR(kr, std::pow(hr, g.knee_exponent), 0.01) << "Froude " << f;
  }
}

}  // namespace
}  // namespace tandem::sim
