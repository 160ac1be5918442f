// Reading the sagittal marker set out of a C3D file (io/markers.hpp): the named markers, their unit,
// the frames where all are valid and the events; the angles themselves are fit's
// (tests/fit/markers_test.cpp). Every refusal names the file, the marker and the frame.
#include "tandem/io/markers.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "fit/synthetic_leg.hpp"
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
  {
    C3dFile f = leg.make();  // a gap inside
    f.points(120, 3 * f.point_index("L_FAL") + 2) = std::nan("");
    expect_error<DataError>([&] { (void)sagittal_from_markers(f); },
                            {"synthetic.c3d", "marker \"L_FAL\" is missing in frame 121"});
  }
  {
    C3dFile f = leg.make();  // two gaps in one frame: the pelvis marker is named first, as before
    f.points(130, 3 * f.point_index("L_FAL")) = std::nan("");
    f.points(130, 3 * f.point_index("R_IPS")) = std::nan("");
    expect_error<DataError>([&] { (void)sagittal_from_markers(f); }, {"marker \"R_IPS\" is missing in frame 131"});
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

}  // namespace
}  // namespace tandem::io
