#include "tandem/io/c3d.hpp"

#include <cmath>
#include <cstring>
#include <random>

#include "io/c3d_writer.hpp"
#include "io/temp_files.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using test::expect_error;
using test::repo_path;
using test::TempDir;

constexpr double kD2R = 3.14159265358979323846 / 180.0;
const std::string kPig = "data/btk_plugingait/PiG_Motion3_FF.c3d";

const char* kPigCsvMap = R"({"time": {"column": "time_s"}, "columns": {
    "hip_flexion_l_deg":  {"joint": "hip",  "side": "left",  "unit": "deg", "sign": 1},
    "knee_flexion_l_deg": {"joint": "knee", "side": "left",  "unit": "deg", "sign": 1},
    "hip_flexion_r_deg":  {"joint": "hip",  "side": "right", "unit": "deg", "sign": 1},
    "knee_flexion_r_deg": {"joint": "knee", "side": "right", "unit": "deg", "sign": 1}}})";

/// The C3D angles equal the exported CSV (4 decimals in degrees) sample by sample, and so do events.
void expect_c3d_equals_csv(const std::string& c3d, const std::string& csv, const std::string& events_csv,
                           const std::string& suffix) {
  const Trial a = read_c3d_trial(c3d, plugin_gait_map(suffix));
  const Trial b = read_csv(csv, parse_column_map(kPigCsvMap, "pig csv map"));
  ASSERT_EQ(a.time.size(), b.time.size());
  EXPECT_LT((a.time - b.time).cwiseAbs().maxCoeff(), 1e-9);
  for (Side s : {Side::kLeft, Side::kRight})
    for (Joint j : {Joint::kHip, Joint::kKnee}) {
      const double err = (a.get(j, s).values - b.get(j, s).values).cwiseAbs().maxCoeff() / kD2R;
      EXPECT_LT(err, 0.5e-4 + 1e-9) << to_string(j) << " " << to_string(s) << " max |C3D - CSV| deg";
    }
  const auto ev = read_events_csv(events_csv);
  ASSERT_EQ(a.events.size(), ev.size());
  for (std::size_t k = 0; k < ev.size(); ++k) {
    EXPECT_NEAR(a.events[k].time, ev[k].time, 1e-5) << k;
    EXPECT_EQ(a.events[k].side, ev[k].side) << k;
    EXPECT_EQ(a.events[k].label, ev[k].label) << k;
  }
}

TEST(C3dReader, PlugInGaitHeaderParametersAndMetadata) {
  const C3dFile f = read_c3d(repo_path(kPig));
  EXPECT_EQ(f.processor, C3dProcessor::kIntel);
  EXPECT_TRUE(f.float_storage);
  EXPECT_NEAR(f.point_scale, 0.1, 1e-7);
  EXPECT_DOUBLE_EQ(f.point_rate, 100.0);
  EXPECT_EQ(f.first_frame, 725);
  EXPECT_EQ(f.frames, 293);
  EXPECT_EQ(f.point_labels.size(), 97u);
  EXPECT_EQ(f.point_labels[0], "LASI");
  EXPECT_DOUBLE_EQ(f.analog_rate, 1000.0);
  EXPECT_EQ(f.analog_per_frame, 10);
  EXPECT_EQ(f.analog.rows(), 2930);
  EXPECT_EQ(f.analog.cols(), 34);
  EXPECT_EQ(f.analog_labels[2], "Fz1");
  EXPECT_EQ(f.analog_units[3], "Nmm");
  EXPECT_EQ(f.get("POINT", "ANGLE_UNITS").strings[0], "deg");
  EXPECT_EQ(f.get("point", "labels").type, -1);  // look-ups ignore case
  expect_error<DataError>([&] { (void)f.get("POINT", "NOPE"); }, {"PiG_Motion3_FF.c3d", "POINT:NOPE", "missing"});
  EXPECT_EQ(f.events.size(), 12u);
  const Trial t = c3d_to_trial(f, plugin_gait_map("V"));
  EXPECT_DOUBLE_EQ(t.metadata.at("leg_length_left_m"), 0.92);
  EXPECT_DOUBLE_EQ(t.metadata.at("leg_length_right_m"), 0.92);
  EXPECT_DOUBLE_EQ(t.metadata.at("body_mass_kg"), 74.0);
  EXPECT_DOUBLE_EQ(t.metadata.at("PROCESSING:InterAsisDistance"), static_cast<double>(245.23599243164062f));
  EXPECT_EQ(t.analog.size(), 34u);
  EXPECT_EQ(t.analog_time.size(), 2930);
  EXPECT_DOUBLE_EQ(t.analog_time(10), t.time(1));
  // vertical force of plate 1: a foot on it sometime, nothing impossible
  const Eigen::VectorXd fz = f.analog.col(2);
  EXPECT_GT(fz.cwiseAbs().maxCoeff(), 300.0);
}

TEST(C3dReader, PlugInGaitAnglesEqualTheExportedCsv) {
  expect_c3d_equals_csv(repo_path(kPig), repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"),
                        repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv"), "V");
}

TEST(C3dReaderShared, FlatFootFullAnglesEqualTheExportedCsv) {
  TANDEM_REQUIRE_SHARED(c3d, "btk_plugingait_c3d/PiG_Motion-FlatFoot-Full.c3d");
  TANDEM_REQUIRE_SHARED(csv, "btk_plugingait_c3d/PiG_Motion-FlatFoot-Full_angles.csv");
  TANDEM_REQUIRE_SHARED(ev, "btk_plugingait_c3d/PiG_Motion-FlatFoot-Full_events.csv");
  expect_c3d_equals_csv(c3d, csv, ev, "");
  EXPECT_DOUBLE_EQ(read_c3d_trial(c3d, plugin_gait_map("")).metadata.at("leg_length_left_m"), 0.8);
}

TEST(C3dReaderShared, EverySchreiberC3dReadsWithFootEventsOnBothSides) {
  TANDEM_REQUIRE_SHARED(root, "schreiber2019_subset");
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (e.path().extension() != ".c3d" || e.path().string().find("dynamic") == std::string::npos) continue;
    const C3dFile f = read_c3d(e.path().string());
    Trial t;
    t.events = f.events;
    // this data set numbers its strikes ("Foot Strike1", "Foot Strike2"): say so explicitly
    rename_events(t, {{"Foot Strike1", kFootStrike}, {"Foot Strike2", kFootStrike}});
    EXPECT_DOUBLE_EQ(f.point_rate, 100.0) << e.path();
    EXPECT_DOUBLE_EQ(f.analog_rate, 1500.0) << e.path();
    int strikes_l = 0, strikes_r = 0;
    for (const auto& ev : t.events) {
      strikes_l += ev.label == kFootStrike && ev.side == Side::kLeft;
      strikes_r += ev.label == kFootStrike && ev.side == Side::kRight;
      EXPECT_GE(ev.time, f.frame_time(0) - 1e-6) << e.path();
      EXPECT_LE(ev.time, f.frame_time(f.frames - 1) + 1e-6) << e.path();
    }
    EXPECT_GE(strikes_l, 1) << e.path();
    EXPECT_GE(strikes_r, 1) << e.path();
    ++n;
  }
  EXPECT_EQ(n, 20);
}

class C3dFormats : public ::testing::TestWithParam<std::tuple<C3dProcessor, bool>> {};

TEST_P(C3dFormats, SyntheticFileReadsBackItsKnownValues) {
  const auto [proc, floats] = GetParam();
  const test::SynthC3d s = test::synth(proc, floats);
  TempDir d;
  const std::string p = d.write("synth.c3d", test::write_c3d(s));
  const C3dFile f = read_c3d(p);
  EXPECT_EQ(f.processor, proc);
  EXPECT_EQ(f.float_storage, floats);
  EXPECT_NEAR(f.point_scale, 0.1, 1e-7);
  EXPECT_EQ(f.first_frame, 11);
  EXPECT_EQ(f.frames, 5);
  ASSERT_EQ(f.point_labels.size(), 2u);
  EXPECT_EQ(f.point_labels[1], "M1");
  const double tol = 1e-4;  // int16 storage: multiples of the 0.1 scale are exact up to float rounding of 0.1
  for (int fr = 0; fr < s.frames; ++fr)
    for (int pt = 0; pt < 2; ++pt)
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(f.points(fr, 3 * pt + k), s.points[static_cast<std::size_t>(fr)][static_cast<std::size_t>(pt)][static_cast<std::size_t>(k)], tol)
            << fr << " " << pt << " " << k;
  EXPECT_NEAR(f.residuals(0, 0), 0.7, 1e-6);  // residual byte 7 x scale 0.1
  // analog: (raw - offset) * scale * gen_scale
  ASSERT_EQ(f.analog.rows(), 10);
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 2; ++c)
      EXPECT_NEAR(f.analog(r, c),
                  (s.analog_raw[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] - s.analog_offset[static_cast<std::size_t>(c)]) *
                      s.analog_scale[static_cast<std::size_t>(c)] * s.gen_scale,
                  1e-9);
  EXPECT_DOUBLE_EQ(f.analog_rate, 200.0);
  ASSERT_EQ(f.events.size(), 2u);
  EXPECT_NEAR(f.events[0].time, 0.12, 1e-6);
  EXPECT_EQ(f.events[0].side, Side::kLeft);
  EXPECT_EQ(f.events[1].label, kFootOff);
  ColumnMap m;
  m.origin = "synthetic map";
  m.add("LHipAngles.X", Joint::kHip, Side::kLeft, Quantity::kAngle, Unit::kAuto, 1);
  const Trial t = c3d_to_trial(f, m);
  EXPECT_DOUBLE_EQ(t.time(0), 0.1);  // (first_frame - 1) / rate
  EXPECT_NEAR(t.get(Joint::kHip, Side::kLeft).values(3), 13.0 * kD2R, 1e-6);
  EXPECT_NEAR(t.metadata.at("leg_length_left_m"), 0.905, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(AllProcessorsAndStorages, C3dFormats,
                         ::testing::Combine(::testing::Values(C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips),
                                            ::testing::Bool()),
                         [](const ::testing::TestParamInfo<std::tuple<C3dProcessor, bool>>& i) {
                           const C3dProcessor p = std::get<0>(i.param);
                           return std::string(p == C3dProcessor::kIntel ? "Intel" : p == C3dProcessor::kDec ? "Dec" : "Mips") +
                                  (std::get<1>(i.param) ? "Float" : "Int16");
                         });

TEST(C3dReader, UnsignedIntegerAnalogAboveInt16Range) {
  for (C3dProcessor proc : {C3dProcessor::kIntel, C3dProcessor::kMips}) {
    test::SynthC3d s = test::synth(proc, false);
    s.unsigned_analog = true;
    s.analog_offset = {2048, 0};
    for (auto& row : s.analog_raw) row[0] = 40000;  // above 32767: wrong if read as signed
    TempDir d;
    const C3dFile f = read_c3d(d.write("unsigned.c3d", test::write_c3d(s)));
    EXPECT_NEAR(f.analog(0, 0), (40000.0 - 2048.0) * 2.0 * 0.25, 1e-9);
  }
}

TEST(C3dReader, DecFloatDecodingOfKnownBitPatterns) {
  // VAX F_floating 1.0 is stored as bytes 80 40 00 00; -2.5 as 20 C1 00 00 (value = IEEE(bytes 2,3,0,1) / 4).
  test::SynthC3d s = test::synth(C3dProcessor::kDec, true);
  const std::string bytes = test::write_c3d(s);
  // header words 11-12 hold the frame rate 100.0: IEEE 0x42C80000, x 4 = 0x43C80000, words swapped -> C8 43 00 00
  EXPECT_EQ(static_cast<unsigned char>(bytes[20]), 0xC8);
  EXPECT_EQ(static_cast<unsigned char>(bytes[21]), 0x43);
  EXPECT_EQ(static_cast<unsigned char>(bytes[22]), 0x00);
  EXPECT_EQ(static_cast<unsigned char>(bytes[23]), 0x00);
  TempDir d;
  EXPECT_DOUBLE_EQ(read_c3d(d.write("dec.c3d", bytes)).point_rate, 100.0);
}

TEST(C3dReader, GapInAMappedPointIsAnErrorNotASilentHole) {
  test::SynthC3d s = test::synth(C3dProcessor::kIntel, true);
  s.invalid.assign(5, {false, false});
  s.invalid[3][0] = true;
  TempDir d;
  const std::string p = d.write("gap.c3d", test::write_c3d(s));
  const C3dFile f = read_c3d(p);
  EXPECT_TRUE(std::isnan(f.points(3, 0)));
  EXPECT_FALSE(std::isnan(f.points(2, 0)));
  ColumnMap m;
  m.origin = "m";
  m.add("LHipAngles.X", Joint::kHip, Side::kLeft, Quantity::kAngle, Unit::kDeg, 1);
  expect_error<DataError>([&] { c3d_to_trial(f, m); }, {"gap.c3d", "LHipAngles", "invalid", "frame 14"});
  ColumnMap r = m;
  r.columns[0].unit = Unit::kRad;  // contradicts POINT:ANGLE_UNITS
  s.invalid.clear();
  const C3dFile g = read_c3d(d.write("ok.c3d", test::write_c3d(s)));
  expect_error<DataError>([&] { c3d_to_trial(g, r); }, {"ok.c3d", "says rad", "ANGLE_UNITS is deg"});
  ColumnMap x = m;
  x.columns[0].column = "LHipAngles";
  expect_error<DataError>([&] { c3d_to_trial(g, x); }, {"ok.c3d", ".X, .Y or .Z"});
  x.columns[0].column = "RHipAngles.X";
  expect_error<DataError>([&] { c3d_to_trial(g, x); }, {"ok.c3d", "RHipAngles", "not in POINT:LABELS"});
  x.columns[0].column = "M1.X";
  x.columns[0].unit = Unit::kAuto;
  expect_error<DataError>([&] { c3d_to_trial(g, x); }, {"ok.c3d", "M1", "auto"});
}

TEST(C3dReader, CorruptedCopiesOfTheVendoredFileGiveTheProblemAndPlace) {
  TempDir d;
  const std::string good = test::slurp(repo_path(kPig));
  auto mutate = [&](const std::string& name, auto&& fn) {
    std::string s = good;
    fn(s);
    return d.write(name, s);
  };
  const std::size_t pstart = (static_cast<unsigned char>(good[0]) - 1) * 512;
  // truncated: in the data section, in the parameter section, inside the header
  expect_error<DataError>([&] { read_c3d(mutate("cut.c3d", [](std::string& s) { s.resize(s.size() - 20000); })); },
                          {"cut.c3d", "data section", "needs", "complete frames", "truncated"});
  expect_error<DataError>([&] { read_c3d(mutate("cut_params.c3d", [](std::string& s) { s.resize(2000); })); },
                          {"cut_params.c3d", "parameter section", "truncated"});
  expect_error<DataError>([&] { read_c3d(mutate("cut_header.c3d", [](std::string& s) { s.resize(100); })); },
                          {"cut_header.c3d", "header block", "truncated"});
  expect_error<DataError>([&] { read_c3d(d.write("empty.c3d", "")); }, {"empty.c3d", "truncated"});
  // wrong magic
  expect_error<DataError>([&] { read_c3d(mutate("magic.c3d", [](std::string& s) { s[1] = 0x51; })); },
                          {"magic.c3d", "header byte 2 is 81", "not a C3D file"});
  // parameter block pointer: beyond the file; onto a data block; zero
  expect_error<DataError>([&] { read_c3d(mutate("pptr_far.c3d", [](std::string& s) { s.resize(4096); s[0] = 10; })); },
                          {"pptr_far.c3d", "parameter section header", "truncated"});
  expect_error<DataError>([&] { read_c3d(mutate("pptr_data.c3d", [](std::string& s) { s[0] = 40; })); },
                          {"pptr_data.c3d", "processor byte", "bad parameter section pointer"});
  expect_error<DataError>([&] { read_c3d(mutate("pptr_zero.c3d", [](std::string& s) { s[0] = 0; })); },
                          {"pptr_zero.c3d", "parameter section pointer is block 0"});
  // processor byte
  expect_error<DataError>([&] { read_c3d(mutate("proc.c3d", [&](std::string& s) { s[pstart + 3] = 87; })); },
                          {"proc.c3d", "processor byte 87"});
  // bad parameter block: the first entry's offset to the next points into the data section
  expect_error<DataError>([&] { read_c3d(mutate("poff.c3d", [&](std::string& s) {
                            const std::size_t nlen = static_cast<std::size_t>(std::abs(static_cast<signed char>(s[pstart + 4])));
                            s[pstart + 4 + 2 + nlen] = static_cast<char>(0xFF);
                            s[pstart + 4 + 2 + nlen + 1] = 0x7F;
                          })); },
                          {"poff.c3d", "reached from the entry at byte offset " + std::to_string(pstart + 4), "offset 32767",
                           "bad parameter block"});
  // a parameter's data type byte corrupted (TRIAL:ACTUAL_START_FIELD is the second entry of this file)
  expect_error<DataError>([&] { read_c3d(mutate("ptype.c3d", [&](std::string& s) {
                            const std::size_t g = pstart + 4;
                            const std::size_t gl = static_cast<std::size_t>(std::abs(static_cast<signed char>(s[g])));
                            const auto goff = static_cast<std::size_t>(static_cast<unsigned char>(s[g + 2 + gl]) |
                                                                       (static_cast<unsigned char>(s[g + 3 + gl]) << 8));
                            const std::size_t q = g + 2 + gl + goff;  // first parameter
                            const std::size_t ql = static_cast<std::size_t>(std::abs(static_cast<signed char>(s[q])));
                            s[q + 2 + ql + 2] = 3;
                          })); },
                          {"ptype.c3d", "data type 3", "bad parameter block"});
  // inconsistent counts: header last frame (words 5) one higher than POINT:FRAMES; header point count
  expect_error<DataError>([&] { read_c3d(mutate("frames.c3d", [](std::string& s) { s[8] = static_cast<char>(s[8] + 1); })); },
                          {"frames.c3d", "header frames 725..1018", "TRIAL:ACTUAL", "inconsistent sample counts"});
  expect_error<DataError>([&] { read_c3d(mutate("frames2.c3d", [](std::string& s) {
                            s[8] = static_cast<char>(s[8] + 1);
                            const std::size_t at = s.find("ACTUAL_END_FIELD");  // its value follows: offset(2) type(1) ndim(1) dim(1)
                            s[at + 16 + 5] = static_cast<char>(s[at + 16 + 5] + 1);
                          })); },
                          {"frames2.c3d", "POINT:FRAMES is 293", "make 294", "inconsistent sample counts"});
  expect_error<DataError>([&] { read_c3d(mutate("npoints.c3d", [](std::string& s) { s[2] = static_cast<char>(s[2] + 1); })); },
                          {"npoints.c3d", "POINT:USED is 97", "header says 98"});
  expect_error<DataError>([&] { read_c3d(mutate("analog.c3d", [](std::string& s) { s[4] = static_cast<char>(s[4] + 10); })); },
                          {"analog.c3d", "ANALOG:USED is 34", "35 channels"});
  // data start pointer (header word 9) disagrees with POINT:DATA_START
  expect_error<DataError>([&] { read_c3d(mutate("dstart.c3d", [](std::string& s) { s[16] = static_cast<char>(s[16] + 1); })); },
                          {"dstart.c3d", "POINT:DATA_START is block 19", "header says block 20"});
  // absent
  expect_error<DataError>([&] { read_c3d("/nonexistent/x.c3d"); }, {"/nonexistent/x.c3d", "cannot open"});
}

TEST(C3dReader, RandomCorruptionOfHeaderAndParametersNeverCrashes) {
  // Random bytes in the header and parameter section (and random truncation): every outcome is a
  // clean read or a DataError; anything else (another exception, a crash, a sanitizer report) fails.
  TempDir d;
  const std::string good = test::slurp(repo_path(kPig));
  const std::size_t data_at = 18 * 512;  // PiG_Motion3_FF: data from block 19
  std::mt19937 rng(12345);
  int errors = 0, reads = 0;
  for (int it = 0; it < 150; ++it) {
    std::string s = good;
    const int nflip = 1 + static_cast<int>(rng() % 6);
    for (int k = 0; k < nflip; ++k) s[rng() % data_at] = static_cast<char>(rng() & 0xFF);
    if (it % 5 == 0) s.resize(rng() % s.size());
    const std::string p = d.write("fuzz.c3d", s);
    try {
      const C3dFile f = read_c3d(p);
      (void)c3d_to_trial(f, plugin_gait_map("V"));
      ++reads;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("fuzz.c3d"), std::string::npos) << e.what();
      ++errors;
    }
  }
  EXPECT_EQ(errors + reads, 150);
  EXPECT_GT(errors, 30);  // most corruptions are detected
}

TEST(C3dReader, SyntheticCorruptionsOfEventsAndRates) {
  TempDir d;
  test::SynthC3d s = test::synth(C3dProcessor::kIntel, false);
  const std::string good = test::write_c3d(s);
  // header frame rate differs from POINT:RATE (float at bytes 20-23)
  std::string r = good;
  const float bad_rate = 120.0f;
  std::memcpy(&r[20], &bad_rate, 4);
  expect_error<DataError>([&] { read_c3d(d.write("rate.c3d", r)); }, {"rate.c3d", "header frame rate 120", "POINT:RATE 100"});
  // truncated by a single byte in the last frame
  expect_error<DataError>([&] {
    std::string t = good;
    // the data section of the synthetic file is padded to a block; drop the padding and one byte
    const C3dFile f = read_c3d(d.write("full.c3d", t));
    const std::size_t data_bytes = static_cast<std::size_t>(f.frames) * (2 * 4 + 2 * 2) * 2;
    const std::size_t start = t.size() - 512;  // one data block
    t.resize(start + data_bytes - 1);
    read_c3d(d.write("onebyte.c3d", t));
  }, {"onebyte.c3d", "needs 120 bytes for 5 frames", "holds 119", "4 complete frames", "truncated"});
  // EVENT:USED claims more events than EVENT:TIMES holds
  test::SynthC3d e = s;
  e.event_used = 3;
  expect_error<DataError>([&] { read_c3d(d.write("events.c3d", test::write_c3d(e))); },
                          {"events.c3d", "EVENT:TIMES holds 2 events", "EVENT:USED says 3"});
}

}  // namespace
}  // namespace tandem::io
