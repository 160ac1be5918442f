// C3D force platforms (FORCE_PLATFORM group, types 1-4): forces from hand-built files against hand
// sums and matrix products, the two conformance files of c3d.org sample10 (the same plate data as a
// type 2 and a type 4 plate) against each other, and the bundled Plug-in-Gait trial's plate contacts
// against its own Vicon events.
#include <gtest/gtest.h>

#include <cmath>

#include "io/temp_files.hpp"
#include "tandem/fit/gait.hpp"
#include "tandem/io/c3d.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

C3dParameter param(const std::string& g, const std::string& n, std::vector<double> v, std::vector<int> dims) {
  C3dParameter p;
  p.group = g;
  p.name = n;
  p.type = 2;
  p.numbers = std::move(v);
  p.dims = std::move(dims);
  return p;
}

// One plate of `type` over `channels` analog channels with values ch(i, c) = (c + 1) * 10 + i.
C3dFile plate_file(int type, int channels) {
  C3dFile f;
  f.path = "synthetic.c3d";
  f.point_rate = 100;
  f.analog_rate = 1000;
  f.analog_per_frame = 10;
  f.frames = 1;
  f.analog.resize(10, channels);
  for (int i = 0; i < 10; ++i)
    for (int c = 0; c < channels; ++c) f.analog(i, c) = (c + 1) * 10.0 + i;
  f.analog_units.assign(static_cast<std::size_t>(channels), "N");
  f.analog_labels.assign(static_cast<std::size_t>(channels), "ch");
  const int k = type == 3 ? 8 : 6;
  std::vector<double> ch;
  for (int c = 0; c < k; ++c) ch.push_back(c + 1);
  f.parameters["FORCE_PLATFORM:USED"] = param("FORCE_PLATFORM", "USED", {1}, {});
  f.parameters["FORCE_PLATFORM:TYPE"] = param("FORCE_PLATFORM", "TYPE", {double(type)}, {1});
  f.parameters["FORCE_PLATFORM:CHANNEL"] = param("FORCE_PLATFORM", "CHANNEL", ch, {k, 1});
  f.parameters["FORCE_PLATFORM:CORNERS"] =
      param("FORCE_PLATFORM", "CORNERS", {0, 0, 0, 500, 0, 0, 500, 400, 0, 0, 400, 0}, {3, 4, 1});
  return f;
}

TEST(C3dForcePlates, TypesOneToFourGiveTheForcesFromTheirChannels) {
  for (int type : {1, 2}) {
    const C3dFile f = plate_file(type, 6);
    const auto plates = c3d_force_plates(f);
    ASSERT_EQ(plates.size(), 1u);
    EXPECT_EQ(plates[0].type, type);
    EXPECT_NEAR(plates[0].centre()(0), 250, 1e-12);
    EXPECT_NEAR(plates[0].centre()(1), 200, 1e-12);
    const Eigen::MatrixXd F = c3d_plate_forces(f, plates[0]);
    EXPECT_DOUBLE_EQ(F(3, 0), 13);  // channel 1 at sample 3
    EXPECT_DOUBLE_EQ(F(3, 2), 33);  // channel 3
  }
  {  // Kistler: fx12 + fx34, fy14 + fy23, fz1 + fz2 + fz3 + fz4
    const C3dFile f = plate_file(3, 8);
    const Eigen::MatrixXd F = c3d_plate_forces(f, c3d_force_plates(f)[0]);
    EXPECT_DOUBLE_EQ(F(2, 0), 12 + 22);
    EXPECT_DOUBLE_EQ(F(2, 1), 32 + 42);
    EXPECT_DOUBLE_EQ(F(2, 2), 52 + 62 + 72 + 82);
  }
  {  // type 4: F = CAL * channels, CAL stored column-major (first index the output)
    C3dFile f = plate_file(4, 6);
    f.analog_units.assign(6, "V");  // a type 4 plate's channels are volts: CAL_MATRIX makes newtons
    std::vector<double> cal(36, 0.0);
    for (int i = 0; i < 6; ++i) cal[static_cast<std::size_t>(i + 6 * i)] = 2.0;
    cal[2 + 6 * 0] = 0.5;  // Fz picks up 0.5 x channel 1 (crosstalk)
    f.parameters["FORCE_PLATFORM:CAL_MATRIX"] = param("FORCE_PLATFORM", "CAL_MATRIX", cal, {6, 6, 1});
    const Eigen::MatrixXd F = c3d_plate_forces(f, c3d_force_plates(f)[0]);
    EXPECT_DOUBLE_EQ(F(1, 0), 2 * 11.0);
    EXPECT_DOUBLE_EQ(F(1, 2), 2 * 31.0 + 0.5 * 11.0);
  }
}

TEST(C3dForcePlates, InconsistentGroupsAreNamedErrors) {
  C3dFile f = plate_file(5, 6);
  test::expect_error<DataError>([&] { (void)c3d_force_plates(f); }, {"synthetic.c3d", "FORCE_PLATFORM:TYPE", "type 5"});
  f = plate_file(2, 6);
  f.parameters["FORCE_PLATFORM:CHANNEL"].numbers[2] = 9;
  test::expect_error<DataError>([&] { (void)c3d_force_plates(f); }, {"CHANNEL", "analog channel 9 does not exist"});
  f = plate_file(4, 6);
  test::expect_error<DataError>([&] { (void)c3d_force_plates(f); }, {"CAL_MATRIX", "6 x 6"});
  f = plate_file(2, 6);
  f.analog_units[2] = "V";
  test::expect_error<DataError>([&] { (void)c3d_plate_forces(f, c3d_force_plates(f)[0]); }, {"is in \"V\", expected N"});
}

// The bundled Plug-in-Gait trial has 3 force plates: the contacts found on them fall on the file's own
// (Vicon) Foot Strike events, and each is assigned to the foot of that event.
TEST(C3dForcePlates, PlugInGaitContactsMatchTheFilesOwnFootStrikes) {
  const C3dFile f = read_c3d(test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"));
  const auto plates = c3d_force_plates(f);
  ASSERT_EQ(plates.size(), 3u);
  const Eigen::VectorXd t = c3d_analog_time(f);
  std::vector<Eigen::VectorXd> fz;
  for (const auto& p : plates) fz.push_back(fit::compressive(c3d_plate_forces(f, p).col(2)));
  std::vector<Event> ev = f.events;
  canonical_event_labels(ev);
  fit::ContactParams cp;
  cp.on_n = 50;
  cp.off_n = 20;
  const auto contacts = fit::assign_plate_contacts(t, fz, ev, cp);
  ASSERT_GE(contacts.size(), 2u);
  int assigned = 0;
  for (const auto& c : contacts) {
    if (c.side == Side::kNone) continue;
    ++assigned;
    double best = 1e9;
    for (const auto& e : ev)
      if (e.label == kFootStrike && e.side == c.side) best = std::min(best, std::abs(e.time - c.on));
    EXPECT_LT(best, 0.05) << "plate " << c.plate << " contact at " << c.on << " s";
    EXPECT_GT(c.off - c.on, 0.4);  // a walking stance
    const double peak = fz[static_cast<std::size_t>(c.plate)].maxCoeff();
    EXPECT_GT(peak, 400);  // an adult's stance: several hundred N
    EXPECT_LT(peak, 2000);
  }
  EXPECT_GE(assigned, 2);
}

// c3d.org sample10: type-2a.c3d and type-4a.c3d hold the same plate data, once as a type 2 plate (the
// sensitivity matrix's diagonal) and once as a type 4 plate (the whole matrix): the vertical forces
// agree to the matrix's crosstalk, a few per cent.
TEST(C3dForcePlatesShared, TypeTwoAndTypeFourOfTheSameDataAgree) {
  TANDEM_REQUIRE_SHARED(dir, "c3d_samples/c3d.org/sample10");
  const C3dFile a = read_c3d(dir + "/type-2a.c3d"), b = read_c3d(dir + "/type-4a.c3d");
  const auto pa = c3d_force_plates(a), pb = c3d_force_plates(b);
  ASSERT_FALSE(pa.empty());
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t k = 0; k < pa.size(); ++k) {
    EXPECT_EQ(pa[k].type, 2);
    EXPECT_EQ(pb[k].type, 4);
    const Eigen::VectorXd za = c3d_plate_forces(a, pa[k]).col(2), zb = c3d_plate_forces(b, pb[k]).col(2);
    ASSERT_EQ(za.size(), zb.size());
    const double scale = za.cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 10);
    EXPECT_LT((za - zb).cwiseAbs().maxCoeff(), 0.05 * scale) << "plate " << k + 1;
  }
}

}  // namespace
}  // namespace tandem::io
