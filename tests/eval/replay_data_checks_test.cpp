// What replay says about its data: no progression (no stride length or speed error, a warning),
// angles in the wrong unit (a clear error), the load from a C3D's force plates (the stances off
// them synthesised) instead of a synthesised one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "io/temp_files.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/csv_reader.hpp"
#include "test_util.hpp"

namespace tandem::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Two strides of a sinusoidal gait at 1 Hz, 100 Hz, both legs, with heel strikes and toe offs.
io::Trial gait(double knee_scale = 1.0) {
  io::Trial t;
  t.source = "synthetic";
  const int n = 301;
  t.time = Eigen::VectorXd::LinSpaced(n, 0, 3);
  for (io::Side s : {io::Side::kLeft, io::Side::kRight}) {
    const double ph = s == io::Side::kLeft ? 0 : kPi;
    io::Channel hip{io::Joint::kHip, s, io::Quantity::kAngle, "hip", Eigen::VectorXd(n)};
    io::Channel knee{io::Joint::kKnee, s, io::Quantity::kAngle, "knee", Eigen::VectorXd(n)};
    for (int i = 0; i < n; ++i) {
      hip.values(i) = 0.4 * std::sin(2 * kPi * t.time(i) + ph);
      knee.values(i) = knee_scale * (0.5 - 0.5 * std::cos(2 * kPi * t.time(i) + ph));
    }
    t.channels.push_back(hip);
    t.channels.push_back(knee);
    for (double k : {0.05, 1.05, 2.05}) {
      const double o = s == io::Side::kLeft ? 0 : 0.5;
      t.events.push_back({k + o, s, io::kFootStrike});
      t.events.push_back({k + o + 0.6, s, io::kFootOff});
    }
  }
  io::sort_events(t.events);
  return t;
}

bool has_warning(const ReplayInputs& in, const std::string& s) {
  for (const auto& w : in.warnings)
    if (w.find(s) != std::string::npos) return true;
  return false;
}

TEST(ReplayDataChecks, NoProgressionGivesNoStrideLengthNoSpeedAndAWarning) {
  ReplayTrialOptions o;
  o.sound_side = 'R';
  const io::Trial tr = gait();
  // a pelvis fixed in place (treadmill IK): 1.6 cm of drift in 3 s
  const Eigen::VectorXd fixed = Eigen::VectorXd::LinSpaced(tr.time.size(), 0.0, 0.016);
  const ReplayInputs a = replay_inputs_from_trial(tr, o, fixed);
  EXPECT_EQ(a.progression.size(), 0);
  EXPECT_TRUE(std::isnan(a.reference_speed));
  EXPECT_TRUE(has_warning(a, "no forward progression")) << (a.warnings.empty() ? "" : a.warnings[0]);
  EXPECT_TRUE(has_warning(a, "0.016 m over 3.00 s"));
  // overground at 1.2 m/s: kept, and the speed is its slope
  const Eigen::VectorXd walk = 1.2 * tr.time;
  const ReplayInputs b = replay_inputs_from_trial(tr, o, walk);
  EXPECT_EQ(b.progression.size(), tr.time.size());
  EXPECT_NEAR(b.reference_speed, 1.2, 1e-12);
  EXPECT_FALSE(has_warning(b, "progression"));
}

TEST(ReplayDataChecks, AnglesInTheWrongUnitAreRefusedWithTheReason) {
  ReplayTrialOptions o;
  o.sound_side = 'R';
  // knee in radians read as degrees: 0..1 rad became 0..1 deg
  test::expect_error<io::DataError>([&] { (void)replay_inputs_from_trial(gait(kPi / 180.0), o); },
                                    {"synthetic", "knee angle", "looks like an angle in radians read as degrees"});
  // knee in degrees read as radians: the validation's range error says so
  test::expect_error<io::DataError>([&] { (void)replay_inputs_from_trial(gait(60.0), o); },
                                    {"synthetic", "looks like degrees read as radians"});
  EXPECT_NO_THROW((void)replay_inputs_from_trial(gait(), o));
}

TEST(ReplayDataChecks, EventsOfAnotherVocabularyAreWarnedNotDropped) {
  ReplayTrialOptions o;
  o.sound_side = 'R';
  io::Trial tr = gait();
  for (auto& e : tr.events) e.label = e.label == io::kFootStrike ? "Contact" : "Lift";
  const ReplayInputs a = replay_inputs_from_trial(tr, o);
  EXPECT_TRUE(a.events.empty());
  EXPECT_TRUE(has_warning(a, "'Contact' x6"));
  EXPECT_TRUE(has_warning(a, "none a heel strike or toe off of the prosthetic side"));
  o.event_vocabulary.foot_strike.push_back("Contact");
  o.event_vocabulary.foot_off.push_back("Lift");
  const ReplayInputs b = replay_inputs_from_trial(tr, o);
  EXPECT_EQ(b.events.size(), 12u);
  EXPECT_TRUE(b.warnings.empty());
}

// The bundled Plug-in-Gait C3D has force plates: the prosthetic (left) foot's load is the plate force
// in the 2 stances that land on a plate and the synthesised stance load (the same as without plates,
// sample for sample) in the 2 stances off them; the note counts both.
TEST(ReplayDataChecks, AC3dWithForcePlatesGivesTheMeasuredLoadAndSynthesisesTheStancesOffThem) {
  ReplayTrialOptions o;
  o.trial = test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d");
  o.sound_side = 'R';
  const ReplayInputs in = load_replay_trial(o);
  std::string note;
  for (const auto& n : in.notes)
    if (n.rfind("load:", 0) == 0) note = n;
  EXPECT_NE(note.find("force plate"), std::string::npos) << note;
  EXPECT_NE(note.find(" in 2 stance(s); SYNTHESISED from the events in the 2 stance(s) off the plates (700 N"),
            std::string::npos)
      << note;
  // without the plates: synthesised from the same events throughout
  o.use_force_plates = false;
  const ReplayInputs s = load_replay_trial(o);
  bool synth_only = false;
  for (const auto& n : s.notes) synth_only = synth_only || n.rfind("load: SYNTHESISED", 0) == 0;
  EXPECT_TRUE(synth_only);
  ASSERT_EQ(s.load.size(), in.load.size());
  // per stance of the left foot (heel strike to toe off): the plate force (> 400 N, not the
  // synthesised 700 N profile) or exactly the synthesised load
  std::vector<double> hs, to;
  for (const GaitEvent& e : in.events)
    if (e.side == 'L') (e.kind == GaitEvent::kHeelStrike ? hs : to).push_back(e.t);
  std::sort(hs.begin(), hs.end());
  std::sort(to.begin(), to.end());
  int on_plate = 0, off_plate = 0;
  auto stance = [&](double a, double b) {
    bool same = true;
    double peak = 0;
    for (Eigen::Index i = 0; i < in.t.size(); ++i)
      if (in.t(i) >= a && in.t(i) < b) {
        same = same && in.load(i) == s.load(i);
        peak = std::max(peak, in.load(i));
      }
    if (same) {
      ++off_plate;
    } else {
      ++on_plate;
      EXPECT_GT(peak, 400) << a;
    }
  };
  // a stance open at the record's start (first event a toe off), then each heel strike to its toe off
  if (!to.empty() && (hs.empty() || to.front() < hs.front())) stance(in.t(0), to.front());
  for (double h : hs) {
    const auto it = std::upper_bound(to.begin(), to.end(), h);
    stance(h, it == to.end() ? in.t(in.t.size() - 1) + 1 : *it);
  }
  EXPECT_EQ(on_plate, 2);
  EXPECT_EQ(off_plate, 2);
  EXPECT_GT((in.load.array() < 5).count(), 10);  // swing
}

// The leg length of the prosthetic side comes from the file's PROCESSING parameters (Plug-in Gait
// LLegLength / RLegLength, 920 mm in the bundled C3D); a file without them leaves it unknown.
TEST(ReplayDataChecks, TheLegLengthComesFromTheC3dProcessingParameters) {
  ReplayTrialOptions o;
  o.trial = test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d");
  o.sound_side = 'R';
  EXPECT_DOUBLE_EQ(load_replay_trial(o).leg_length, 0.92);
  o.trial = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");
  EXPECT_TRUE(std::isnan(load_replay_trial(o).leg_length));
}

}  // namespace
}  // namespace tandem::eval
