// The C3D reader against hostile and unusual files: counts checked against the file size before any
// allocation, float parameters range-checked before conversion, the parameter section read by its
// own structure (its block count is only a hint, wrong in several public files), and every error
// naming the file and the place. The public samples are in data/c3d_samples (BTKData, BSD-3-Clause,
// Copyright.txt); the whole c3d_samples folder of the shared data is read by an optional test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "io/c3d_writer.hpp"
#include "io/temp_files.hpp"
#include "tandem/io/c3d.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using test::expect_error;
using test::repo_path;
using test::TempDir;

std::size_t file_size(const std::string& p) { return static_cast<std::size_t>(std::filesystem::file_size(p)); }

TEST(C3dHardening, ZeroPointsAndTwoBillionFramesIsRefusedBeforeAllocating) {
  // 0 points, 0 analog channels, frames 1..2^31-1 from TRIAL:ACTUAL_*_FIELD: no byte bounds the frame
  // count, and c3d_to_trial used to ask for a 17 GB time vector
  TempDir d;
  test::SynthC3d s = test::synth(C3dProcessor::kIntel, false);
  s.labels.clear();
  s.angle_labels.clear();
  s.points.clear();
  s.analog_labels.clear();
  s.analog_scale.clear();
  s.analog_offset.clear();
  s.analog_raw.clear();
  s.analog_per_frame = 0;
  s.actual_first = 1;
  s.actual_last = 2147483647;
  const std::string p = d.write("empty_frames.c3d", test::write_c3d(s));
  EXPECT_LT(file_size(p), 3000u);
  expect_error<DataError>([&] { (void)read_c3d(p); }, {p, "2147483647 frames", "0 points, 0 analog", "corrupt frame counts"});
}

TEST(C3dHardening, HugeFrameCountWithDataIsATruncatedFileNotAnAllocation) {
  TempDir d;
  test::SynthC3d s = test::synth(C3dProcessor::kIntel, true);
  s.actual_first = 1;
  s.actual_last = 2147483647;
  const std::string p = d.write("many.c3d", test::write_c3d(s));
  expect_error<DataError>([&] { (void)read_c3d(p); }, {p, "data section", "2147483647 frames", "truncated file"});
}

TEST(C3dHardening, FloatCountParametersAreRangeCheckedBeforeConversion) {
  // counts stored as floats (type 4) with values no integer holds: the casts were undefined behaviour
  TempDir d;
  struct Case {
    const char* key;
    double value;
    std::string expect;
  };
  // (1e30 as a 32-bit float prints as 1.000000015e+30)
  const Case cases[] = {
      {"EVENT:USED", 1e30, "EVENT:USED is 1.000000015e+30, expected a whole number in [0, 65535]"},
      {"EVENT:USED", -3, "EVENT:USED is -3"},
      {"EVENT:USED", 1.5, "EVENT:USED is 1.5"},
      {"POINT:DATA_START", 1e30, "POINT:DATA_START is 1.000000015e+30"},
      {"POINT:DATA_START", std::nan(""), "POINT:DATA_START is nan"},
      {"POINT:USED", 1e30, "POINT:USED is 1.000000015e+30"},
      {"POINT:FRAMES", -1e30, "POINT:FRAMES is -1.000000015e+30"},
      {"ANALOG:USED", 1e30, "ANALOG:USED is 1.000000015e+30"},
  };
  int k = 0;
  for (const Case& c : cases) {
    // DEC has no NaN: the NaN case in Intel format, the others in both
    for (C3dProcessor proc : {C3dProcessor::kIntel, C3dProcessor::kDec}) {
    if (proc == C3dProcessor::kDec && std::isnan(c.value)) continue;
    test::SynthC3d s = test::synth(proc, false);
    s.float_params[c.key] = c.value;
    const std::string p = d.write("float_" + std::to_string(k++) + ".c3d", test::write_c3d(s));
    expect_error<DataError>([&] { (void)read_c3d(p); }, {p, c.expect});
    }
  }
  // a float count that is a whole number reads like the int16 one
  test::SynthC3d s = test::synth(C3dProcessor::kIntel, false);
  s.float_params["EVENT:USED"] = 2;
  const C3dFile f = read_c3d(d.write("float_ok.c3d", test::write_c3d(s)));
  EXPECT_EQ(f.events.size(), 2u);
}

TEST(C3dHardening, DataPointerInsideTheParametersIsStillABadDataPointer) {
  TempDir d;
  const std::string good = test::slurp(repo_path("data/c3d_samples/ADemo1_rewrite_c3d_pc_integer.c3d"));
  // the header's data block (word 9) and POINT:DATA_START moved from block 9 into the parameters
  std::string s = good;
  s[16] = 5;
  const std::size_t at = s.find("DATA_START");
  ASSERT_NE(at, std::string::npos);
  s[at + 10 + 2 + 2] = 5;  // offset(2) type(1) ndims(1), then the int16 value
  const std::string p = d.write("inside.c3d", s);
  expect_error<DataError>([&] { (void)read_c3d(p); }, {p, "data section pointer is block 5", "inside", "bad data pointer"});
}

// ---- public samples that other readers accept (they used to be refused) -------------------------

const std::string kSamples = "data/c3d_samples/";

TEST(C3dSamples, AdemoFloatAndIntegerCopiesHoldTheSameData) {
  // the same trial written by the same software in float and in integer storage: an independent
  // check of both decodings (their parameter block count, 33-34, overlaps the data from block 9)
  const C3dFile fl = read_c3d(repo_path(kSamples + "ADemo1_rewrite_c3d_pc_float.c3d"));
  const C3dFile in = read_c3d(repo_path(kSamples + "ADemo1_rewrite_c3d_pc_integer.c3d"));
  EXPECT_TRUE(fl.float_storage);
  EXPECT_FALSE(in.float_storage);
  ASSERT_EQ(fl.frames, in.frames);
  ASSERT_EQ(fl.point_labels, in.point_labels);
  ASSERT_EQ(fl.analog_labels, in.analog_labels);
  EXPECT_EQ(fl.point_rate, in.point_rate);
  EXPECT_EQ(fl.first_frame, in.first_frame);
  EXPECT_GT(fl.frames, 100);
  EXPECT_GT(fl.point_labels.size(), 10u);
  // points: equal within the integer file's resolution (POINT:SCALE, mm per count)
  Eigen::Index compared = 0;
  double worst = 0;
  for (Eigen::Index r = 0; r < fl.points.rows(); ++r)
    for (Eigen::Index c = 0; c < fl.points.cols(); ++c) {
      const double a = fl.points(r, c), b = in.points(r, c);
      if (std::isnan(a) || std::isnan(b)) {
        EXPECT_EQ(std::isnan(a), std::isnan(b)) << "frame " << r << " column " << c;
        continue;
      }
      worst = std::max(worst, std::fabs(a - b));
      ++compared;
    }
  EXPECT_GT(compared, 1000);
  EXPECT_LE(worst, in.point_scale + 1e-9) << "scale " << in.point_scale;
  ASSERT_EQ(fl.analog.rows(), in.analog.rows());
  if (fl.analog.size()) {
    const double aw = (fl.analog - in.analog).cwiseAbs().maxCoeff();
    EXPECT_LT(aw, 1e-3 * (1 + in.analog.cwiseAbs().maxCoeff()));
  }
}

TEST(C3dSamples, MacSampleIsAMipsIntegerFileWithSignedAnalog) {
  // c3d.org sample06 readme: an older Motion Analysis file, "analog data in signed format - SGI INT
  // format"; its parameter block count (8) overlaps the data section at block 8
  const std::string p = repo_path(kSamples + "MACsample.c3d");
  const C3dFile f = read_c3d(p);
  EXPECT_EQ(f.processor, C3dProcessor::kMips);
  EXPECT_FALSE(f.float_storage);
  EXPECT_GT(f.frames, 0);
  EXPECT_GT(f.analog.cols(), 0);
  const C3dParameter* fmt = f.find("ANALOG", "FORMAT");
  if (fmt && !fmt->strings.empty()) {
    EXPECT_NE(fmt->strings[0], "UNSIGNED");
  }
  // the data section is exactly the frames the header declares (no guessing): header block x 512
  const std::size_t per_frame = (f.point_labels.size() * 4 + static_cast<std::size_t>(f.analog.cols() * f.analog_per_frame)) * 2;
  const std::size_t data_at = (static_cast<std::size_t>(f.get("POINT", "DATA_START").unsigned16()[0]) - 1) * 512;
  EXPECT_LE(data_at + per_frame * static_cast<std::size_t>(f.frames), file_size(p));
  EXPECT_GT(data_at + per_frame * static_cast<std::size_t>(f.frames), file_size(p) - 512);
}

TEST(C3dSamples, Fp1ParametersRunPastTheirBlockCount) {
  // sample15 (Peak Performance): the block count says 3 blocks, the entries run into a fifth
  const std::string p = repo_path(kSamples + "FP1.C3D");
  const C3dFile f = read_c3d(p);
  EXPECT_GT(f.frames, 0);
  EXPECT_NE(f.find("FORCE_PLATFORM", "CHANNEL"), nullptr);  // the last entry, past block 4
  const std::size_t per_frame = (f.point_labels.size() * 4 + static_cast<std::size_t>(f.analog.cols() * f.analog_per_frame)) *
                                (f.float_storage ? 4 : 2);
  const std::size_t data_at = (static_cast<std::size_t>(f.get("POINT", "DATA_START").unsigned16()[0]) - 1) * 512;
  EXPECT_LE(data_at + per_frame * static_cast<std::size_t>(f.frames), file_size(p));
  EXPECT_GT(data_at + per_frame * static_cast<std::size_t>(f.frames), file_size(p) - 512);
}

TEST(C3dSamples, ParameterOverflowFileKeepsTheParameterBeyondItsBlocks) {
  // BTKData others/README: "Parameter ANALYSIS:VALUES is outside of the parameter section"; BTK's
  // own test expects ANALYSIS:VALUES to be read
  const C3dFile f = read_c3d(repo_path(kSamples + "parameterOverflow.c3d"));
  const C3dParameter* v = f.find("ANALYSIS", "VALUES");
  ASSERT_NE(v, nullptr);
  EXPECT_FALSE(v->numbers.empty());
  EXPECT_EQ(f.processor, C3dProcessor::kDec);
}

// Every C3D of the shared c3d_samples folder: the six files other readers accept read now; the ones
// broken on purpose give an error naming the file (never a crash or an exception of another type).
TEST(C3dSamplesShared, EverySampleReadsOrGivesANamedError) {
  TANDEM_REQUIRE_SHARED(root, "c3d_samples");
  const char* must_read[] = {"c3d.org/sample15/FP1.C3D", "c3d.org/sample15/FP2.C3D", "others/parameterOverflow.c3d",
                             "others/ADemo1_rewrite_c3d_pc_float.c3d", "others/ADemo1_rewrite_c3d_pc_integer.c3d",
                             "c3d.org/sample06/MACsample.c3d"};
  for (const char* f : must_read) {
    SCOPED_TRACE(f);
    EXPECT_NO_THROW((void)read_c3d(root + "/" + f));
  }
  int files = 0, read = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    std::string ext = e.path().extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".c3d") continue;
    ++files;
    try {
      (void)read_c3d(e.path().string());
      ++read;
    } catch (const DataError& x) {
      EXPECT_NE(std::string(x.what()).find(e.path().string()), std::string::npos) << x.what();
    }
  }
  EXPECT_GE(files, 30);
  EXPECT_GE(read, 27);
}

}  // namespace
}  // namespace tandem::io
