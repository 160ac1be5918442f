// Reading the sagittal marker set out of a C3D file (io/markers.hpp): the named markers, their unit,
// the frames where all are valid and the events; the angles themselves are fit's
// (tests/fit/markers_test.cpp). Every refusal names the file, the marker and the frame.
#include "tandem/io/markers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "fit/synthetic_leg.hpp"
#include "io/c3d_edits.hpp"
#include "io/temp_files.hpp"
#include "tandem/fit/markers.hpp"
#include "tandem/fit/mlcm_strides.hpp"
#include "tandem/io/mlcm_groups.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using test::SyntheticLeg;

void expect_same(const fit::SagittalKinematics& a, const fit::SagittalKinematics& b) {
  ASSERT_EQ(a.trial.channels.size(), b.trial.channels.size());
  EXPECT_EQ(a.trial.time, b.trial.time);
  for (std::size_t c = 0; c < a.trial.channels.size(); ++c) {
    EXPECT_EQ(a.trial.channels[c].joint, b.trial.channels[c].joint);
    EXPECT_EQ(a.trial.channels[c].side, b.trial.channels[c].side);
    EXPECT_EQ(a.trial.channels[c].source, b.trial.channels[c].source);
    EXPECT_EQ(a.trial.channels[c].values, b.trial.channels[c].values);  // bit for bit
  }
  EXPECT_EQ(a.progression_m, b.progression_m);
  EXPECT_EQ(a.up, b.up);
  EXPECT_EQ(a.forward, b.forward);
}

TEST(SagittalMarkersReading, TheC3dGivesTheMarkerArraysTheirUnitAndTheEvents) {
  const SyntheticLeg leg;
  const C3dFile f = leg.make();
  long a = -1, b = -1;
  const fit::SagittalMarkers m = read_sagittal_markers(f, {}, &a, &b);
  EXPECT_EQ(a, 0);
  EXPECT_EQ(b, 0);
  EXPECT_EQ(m.source, "synthetic.c3d");
  EXPECT_EQ(m.unit_m, 1e-3);
  const fit::SagittalMarkers drawn = leg.markers();
  EXPECT_EQ(m.time, drawn.time);
  EXPECT_EQ(m.knee[1].label, "R_FLE");
  EXPECT_EQ(m.knee[1].position, drawn.knee[1].position);
  EXPECT_EQ(m.pelvis_posterior[0].label, "L_IPS");
  EXPECT_EQ(m.pelvis_posterior[0].position, drawn.pelvis_posterior[0].position);
  // the wrapper = the reading, fit's computation, the events made canonical and the trim counts
  const fit::SagittalKinematics k = sagittal_from_markers(f);
  expect_same(k, fit::sagittal_from_markers(drawn));
  EXPECT_EQ(k.trial.events_of(kFootStrike).size(), 5u);  // "Foot Strike1" / "Foot Strike2"
  EXPECT_EQ(k.trial.metadata.at("marker_frames_trimmed_start"), 0.0);
  EXPECT_EQ(fit::mlcm_groups_from_strides(k).size(), 3u);  // the canonical events delimit the strides
  // cm and m scale the positions
  C3dFile cm = f;
  cm.parameters["POINT:UNITS"].strings = {"cm"};
  EXPECT_EQ(read_sagittal_markers(cm).unit_m, 1e-2);
}

TEST(SagittalMarkers, GapsUnitsLabelsAndStandingAreClearErrors) {
  const SyntheticLeg leg;
  using test::expect_error;
  {
    C3dFile f = leg.make();  // leading and trailing gaps: trimmed and counted
    f.points.block<3, 3>(0, 3 * f.point_index("R_FLE")).setConstant(std::nan(""));
    f.points.block<2, 3>(leg.frames - 2, 3 * f.point_index("L_IPS")).setConstant(std::nan(""));
    const fit::SagittalKinematics k = sagittal_from_markers(f);
    EXPECT_EQ(k.trial.time.size(), leg.frames - 5);
    EXPECT_EQ(k.trial.metadata.at("marker_frames_trimmed_start"), 3.0);
    EXPECT_EQ(k.trial.metadata.at("marker_frames_trimmed_end"), 2.0);
    EXPECT_NEAR(k.trial.time(0), 0.03, 1e-12);
  }
  SagittalMarkerSet strict;  // every gap inside the record refused
  strict.max_gap_s = 0;
  {
    C3dFile f = leg.make();  // a gap inside: filled by default (one frame), refused with max_gap_s 0
    f.points(120, 3 * f.point_index("L_FAL") + 2) = std::nan("");
    expect_error<DataError>([&] { (void)sagittal_from_markers(f, strict); },
                            {"synthetic.c3d", "marker \"L_FAL\" is missing in frame 121"});
    const fit::SagittalKinematics k = sagittal_from_markers(f), k0 = sagittal_from_markers(leg.make());
    ASSERT_EQ(k.notes.size(), 1u);
    EXPECT_NE(k.notes[0].find("marker \"L_FAL\" missing in frame 121 (1 frame"), std::string::npos) << k.notes[0];
    // the synthetic leg moves smoothly: the filled frame's knee within 0.05 deg of the drawn one
    EXPECT_NEAR(k.trial.get(Joint::kKnee, Side::kLeft).values(120), k0.trial.get(Joint::kKnee, Side::kLeft).values(120),
                deg2rad(0.05));
    EXPECT_TRUE(k0.notes.empty());
  }
  {
    C3dFile f = leg.make();  // two gaps in one frame: the pelvis marker is named first, as before
    f.points(130, 3 * f.point_index("L_FAL")) = std::nan("");
    f.points(130, 3 * f.point_index("R_IPS")) = std::nan("");
    expect_error<DataError>([&] { (void)sagittal_from_markers(f, strict); }, {"marker \"R_IPS\" is missing in frame 131"});
    strict.max_gap_s = -1;
    EXPECT_THROW((void)sagittal_from_markers(f, strict), std::invalid_argument);
  }

  {
    C3dFile f = leg.make();
    f.parameters["POINT:UNITS"].strings = {"in"};
    expect_error<DataError>([&] { (void)sagittal_from_markers(f); }, {"synthetic.c3d", "POINT:UNITS is \"in\""});
  }
  {
    C3dFile f = leg.make();
    SagittalMarkerSet m;
    m.knee = "KNE";
    expect_error<DataError>([&] { (void)sagittal_from_markers(f, m); }, {"synthetic.c3d", "no marker \"L_KNE\""});
    m = {};
    m.pelvis_anterior.clear();
    expect_error<DataError>([&] { (void)sagittal_from_markers(f, m); }, {"synthetic.c3d", "anterior and posterior"});
  }
  {
    C3dFile f = leg.make();  // fewer than 3 frames with every marker
    f.points.block(2, 3 * f.point_index("L_FTC"), leg.frames - 2, 3).setConstant(std::nan(""));
    expect_error<DataError>([&] { (void)sagittal_from_markers(f); }, {"synthetic.c3d", "fewer than 3 frames"});
  }
  {
    SyntheticLeg still = leg;
    still.v = 0.05;  // 0.125 m over 2.5 s: standing or a treadmill (fit's check, the file named)
    expect_error<DataError>([&] { (void)sagittal_from_markers(still.make()); }, {"synthetic.c3d", "overground walking"});
  }
}

// ---- a vendored Schreiber 2019 trial (real markers, real occlusion conventions) ----------------

const char* const kVendored = "data/schreiber2019_subset/2014001_C4_05.c3d";

std::string zero_marker(const std::string& label, long from, long to) {
  return test::c3d_with_zero_marker(test::repo_path(kVendored), label, from, to);
}

TEST(SagittalMarkersVendored, ZeroCoordinatesAreAGapLikeANegativeResidual) {
  test::TempDir d;
  const C3dFile orig = read_c3d(test::repo_path(kVendored));
  const int ftc = orig.point_index("L_FTC");
  ASSERT_GE(ftc, 0);
  // as read, the zeros are a valid point at the lab origin (the reader only knows the residual)
  const C3dFile lead = read_c3d(d.write("lead.c3d", zero_marker("L_FTC", 0, 9)));
  EXPECT_EQ(lead.points(0, 3 * ftc), 0.0);
  // the marker reading leaves them out exactly as the same frames marked invalid (NaN, residual < 0)
  C3dFile nan = orig;
  nan.points.block(0, 3 * ftc, 10, 3).setConstant(std::nan(""));
  long a = -1, b = -1;
  const fit::SagittalMarkers m = read_sagittal_markers(lead, {}, &a, &b);
  EXPECT_EQ(a, 10);
  EXPECT_EQ(b, 0);
  EXPECT_EQ(m.time.size(), orig.frames - 10);
  EXPECT_DOUBLE_EQ(m.time(0), orig.frame_time(10));
  const fit::SagittalKinematics kz = sagittal_from_markers(lead), kn = sagittal_from_markers(nan);
  expect_same(kz, kn);
  EXPECT_EQ(kz.trial.metadata.at("marker_frames_trimmed_start"), 10.0);
  // the thigh angle of the kept frames is the unmodified file's, frame for frame
  const fit::SagittalKinematics k0 = sagittal_from_markers(orig);
  EXPECT_NEAR(kz.trial.channels[0].values(0), k0.trial.channels[0].values(10), 0.05);  // lab frame from fewer frames
  // inside the record, up to 0.1 s of missing frames (the default max_gap_s): filled from the frames
  // around the gap and named in the notes; the knee angle there stays within 0.5 deg of the recorded
  // markers' (5 frames of the lateral epicondyle of the left leg, 100 Hz)
  const std::string inner = d.write("inner.c3d", zero_marker("L_FLE", 80, 84));
  const C3dFile fi = read_c3d(inner);
  const std::string f81 = std::to_string(fi.first_frame + 80), f85 = std::to_string(fi.first_frame + 84);
  const fit::SagittalKinematics kf = sagittal_from_markers(fi);
  ASSERT_EQ(kf.notes.size(), 1u);
  for (const char* part : {"marker \"L_FLE\" missing in frame ", " (5 frames, t = ", "filled by cubic interpolation"})
    EXPECT_NE(kf.notes[0].find(part), std::string::npos) << kf.notes[0];
  EXPECT_NE(kf.notes[0].find(f81 + " to frame " + f85), std::string::npos) << kf.notes[0];
  ASSERT_EQ(kf.trial.time.size(), k0.trial.time.size());
  const Eigen::VectorXd& knee_f = kf.trial.get(Joint::kKnee, Side::kLeft).values;
  const Eigen::VectorXd& knee_0 = k0.trial.get(Joint::kKnee, Side::kLeft).values;
  double worst = 0;
  for (Eigen::Index i = 80; i <= 84; ++i) worst = std::max(worst, std::abs(knee_f(i) - knee_0(i)));
  std::printf("[ marker gap ] 5 frames of L_FLE filled: knee within %.3f deg of the recorded markers'\n", rad2deg(worst));
  EXPECT_GT(worst, 0.0);  // the positions were replaced, not kept
  EXPECT_LT(rad2deg(worst), 0.5);
  for (Eigen::Index i = 0; i < knee_f.size(); ++i)
    if (i < 80 || i > 84) {
      EXPECT_EQ(knee_f(i), knee_0(i)) << i;  // nothing else changed
    }
  // with max_gap_s 0 the same gap is refused, naming the file, the marker, the frames and their times
  SagittalMarkerSet strict;
  strict.max_gap_s = 0;
  test::expect_error<DataError>([&] { (void)sagittal_from_markers(fi, strict); },
                                {"inner.c3d", "marker \"L_FLE\" is missing in frame " + f81 + " to frame " + f85,
                                 "5 frames", "coordinates 0, 0, 0", "gaps of more than 0.000 s are not filled"});
  // a longer gap is refused with the default: 11 frames, 0.11 s
  const C3dFile longer = read_c3d(d.write("long.c3d", zero_marker("L_FLE", 80, 90)));
  test::expect_error<DataError>([&] { (void)sagittal_from_markers(longer); },
                                {"long.c3d", "marker \"L_FLE\" is missing in frame " + f81, "(11 frames",
                                 "gaps of more than 0.100 s are not filled"});
  // one frame is a gap too (the knee angle would otherwise jump to a marker at the lab origin)
  const C3dFile one = read_c3d(d.write("one.c3d", zero_marker("R_FAL", 100, 100)));
  test::expect_error<DataError>([&] { (void)sagittal_from_markers(one, strict); },
                                {"one.c3d", "marker \"R_FAL\" is missing in frame " + std::to_string(one.first_frame + 100),
                                 "(1 frame"});
  EXPECT_EQ(sagittal_from_markers(one).notes.size(), 1u);
  // the longest gap filled by default, 10 frames (0.1 s) of the epicondyle, anywhere in the record
  for (long from = 5; from + 9 < orig.frames - 5; from += 10) {
    const C3dFile g = read_c3d(d.write("ten.c3d", zero_marker("L_FLE", from, from + 9)));
    const fit::SagittalKinematics kg = sagittal_from_markers(g);
    const Eigen::VectorXd& knee_g = kg.trial.get(Joint::kKnee, Side::kLeft).values;
    double w = 0;
    for (long i = from; i <= from + 9; ++i) w = std::max(w, std::abs(knee_g(i) - knee_0(i)));
    std::printf("[ marker gap ] frames %ld..%ld of L_FLE filled: knee within %.3f deg\n", from, from + 9, rad2deg(w));
    EXPECT_LT(rad2deg(w), 1.0) << from;  // 0.12-0.50 deg over the 14 windows of this trial
    EXPECT_GT(rad2deg(w), 0.05) << from;  // replaced positions, not the recorded ones
  }
  // a marker never there is named as such, not as "fewer than 3 frames"
  C3dFile never = orig;
  never.points.block(0, 3 * orig.point_index("R_FLE"), orig.frames, 3).setZero();
  test::expect_error<DataError>([&] { (void)sagittal_from_markers(never); },
                                {kVendored, "marker \"R_FLE\" is missing in all " + std::to_string(orig.frames) + " frames"});
}

TEST(SagittalMarkersVendored, SubjectPrefixBlanksAndCaseFindTheSameMarkers) {
  const C3dFile orig = read_c3d(test::repo_path(kVendored));
  const fit::SagittalKinematics k0 = sagittal_from_markers(orig);
  auto with_labels = [&](auto fn) {
    C3dFile f = orig;
    for (auto& l : f.point_labels) l = fn(l);
    return f;
  };
  // Vicon Nexus "Subject:Marker", blanks around the label, another case: the same angles, bit for bit
  for (const C3dFile& f : {with_labels([](const std::string& l) { return "2014001:" + l; }),
                           with_labels([](const std::string& l) { return "  " + l + " "; }),
                           with_labels([](std::string l) {
                             for (char& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
                             return l;
                           })}) {
    const fit::SagittalKinematics k = sagittal_from_markers(f);
    ASSERT_EQ(k.trial.channels.size(), k0.trial.channels.size());
    for (std::size_t c = 0; c < k.trial.channels.size(); ++c) EXPECT_EQ(k.trial.channels[c].values, k0.trial.channels[c].values);
    EXPECT_EQ(k.progression_m, k0.progression_m);
  }
  // the channel says which label of the file it used
  const fit::SagittalMarkers m = read_sagittal_markers(with_labels([](const std::string& l) { return "2014001:" + l; }));
  EXPECT_EQ(m.knee[0].label, "2014001:L_FLE");
  // an exact label wins over a prefixed one; two prefixed ones are ambiguous
  C3dFile two = orig;
  two.point_labels[static_cast<std::size_t>(orig.point_index("L_FTC"))] = "A:L_FTC";
  two.point_labels[static_cast<std::size_t>(orig.point_index("L_FLE"))] = "B:L_FTC";
  test::expect_error<DataError>([&] { (void)sagittal_from_markers(two); },
                                {kVendored, "marker \"L_FTC\" matches 2 POINT labels (\"A:L_FTC\", \"B:L_FTC\")", "ambiguous"});
  C3dFile gone = orig;
  gone.point_labels[static_cast<std::size_t>(orig.point_index("R_FAL"))] = "R_XXX";
  test::expect_error<DataError>([&] { (void)sagittal_from_markers(gone); },
                                {kVendored, "no marker \"R_FAL\" among the " + std::to_string(orig.point_labels.size()) + " POINT labels"});
}

}  // namespace
}  // namespace tandem::io
