// `tandem fit phase` end to end on the vendored marker trials: --cv --json reports two folds whose
// figures equal the library's leave-one-subject-out, the written file loads and replays; every
// error exits non-zero with one line on stderr and leaves an existing output file untouched.
#ifdef TANDEM_CLI
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/cli_run.hpp"
#include "io/temp_files.hpp"
#include "tandem/eval/phase_training.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/params_phase.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

using test::CliRun;
using test::count_lines;
using test::run_cli;

std::string bundled_c3d() {
  std::string s;
  for (const char* f : {"2014001_C4_05.c3d", "2014001_C5_01.c3d", "2014004_C4_02.c3d"})
    s += " --c3d " + test::repo_path(std::string("data/schreiber2019_subset/") + f);
  return s;
}

TEST(FitPhaseCli, CrossValidatesWritesAFileThatLoadsAndMatchesTheLibrary) {
  test::TempDir dir;
  const std::string out = dir.path("fitted.json");
  const CliRun r = run_cli(dir, "fit phase" + bundled_c3d() + " --cv --json --output " + out + " --name t1");
  ASSERT_EQ(r.rc, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["cross_validation"].is_object());
  ASSERT_EQ(j["cross_validation"]["folds"].size(), 2u);
  EXPECT_EQ(j["fit"]["strides"].get<int>(), 6);
  const io::LoadedPhase<double> l = io::load_phase<double>(out);
  EXPECT_EQ(l.info.name, "t1");
  EXPECT_EQ(l.info.prosthetic_side, io::Side::kNone);  // both legs: "any"
  EXPECT_NE(test::slurp(out).find("\"prosthetic_side\": \"any\""), std::string::npos);
  EXPECT_NE(l.info.source.find("tandem fit phase"), std::string::npos);
  // the library on the same inputs gives the same fold figures
  std::vector<eval::ReplayInputs> trials;
  std::vector<std::string> keys;
  for (const char* f : {"2014001_C4_05.c3d", "2014001_C5_01.c3d", "2014004_C4_02.c3d"}) {
    const io::C3dFile c3d = io::read_c3d(test::repo_path(std::string("data/schreiber2019_subset/") + f));
    const fit::SagittalKinematics k = io::sagittal_from_markers(c3d);
    for (char ps : {'L', 'R'}) {
      eval::ReplayTrialOptions o;
      o.sound_side = ps == 'L' ? 'R' : 'L';
      o.hip_angle_def = io::HipAngleDef::kThighInclination;
      trials.push_back(eval::replay_inputs_from_c3d_markers(c3d, k, o));  // the C3D's force plates
      keys.push_back(std::string(f).substr(0, 7));
    }
  }
  const PhaseParams<double> base = io::load_phase<double>(test::repo_path("params/phase/schreiber2019.json")).params;
  const eval::PhaseLosoResult cv = eval::loso_phase(trials, keys, base);
  EXPECT_NEAR(j["cross_validation"]["mean_rmse_angle_deg"].get<double>(), cv.mean_rmse_angle_deg, 1e-9);
  // the written file drives a replay
  const CliRun rp = run_cli(dir, "replay --params " + out + " --trial " +
                                     test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d") + " --out " +
                                     dir.path("run") + " --json");
  ASSERT_EQ(rp.rc, 0) << rp.err;
  EXPECT_EQ(nlohmann::json::parse(rp.out)["controller"], "phase");
}

TEST(FitPhaseCli, ErrorsAreOneLineAndLeaveTheOutputAlone) {
  test::TempDir dir;
  const std::string out = dir.write("keep.json", "old");
  const std::string c3d = bundled_c3d();
  // usage errors exit 2, a bad file 1 (--force lets it reach the template, which is refused before
  // anything is written), an existing output without --force 1
  const std::pair<std::string, int> cases[] = {
      {"fit phase --output " + out, 2},  // no input
      {"fit phase" + c3d + " --template " + test::repo_path("params/clme/vallery2009_level.json") + " --output " + out +
           " --force",
       1},
      {"fit phase --trial " + test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d") + " --leg-markers A,B,C --output " + out, 2},
      {"fit phase" + c3d + " --output " + out, 1},  // exists
  };
  for (const auto& [args, rc] : cases) {
    const CliRun r = run_cli(dir, args);
    EXPECT_EQ(r.rc, rc) << args << "\n" << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << args << "\n" << r.err;
    EXPECT_EQ(r.err.rfind(rc == 2 ? "tandem: usage error: " : "tandem: error: ", 0), 0u) << r.err;
    EXPECT_EQ(test::slurp(out), "old") << args;
  }
  // option values the parser refuses (CLI11 adds a usage hint line)
  for (const std::string& args : {"fit phase --c3d /nonexistent.c3d --output " + out,
                                  "fit phase" + c3d + " --prosthetic-side middle --output " + out,
                                  "fit phase" + c3d + " --harmonics 12 --output " + out}) {
    const CliRun r = run_cli(dir, args);
    EXPECT_NE(r.rc, 0) << args;
    EXPECT_EQ(test::slurp(out), "old") << args;
  }
}

}  // namespace
}  // namespace tandem
#endif
