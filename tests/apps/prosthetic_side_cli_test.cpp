// One --prosthetic-side on every command (docs/glossary.md, "Prosthetic side"): the same spellings
// accepted (left/l/right/r, any case) and refused (exit 2 naming the accepted values) by replay, sim,
// run, fit and eval; the side recorded in run.json and the log header; a parameter file (or log)
// recorded for the other leg refused, one without the field working for both legs.
#ifdef TANDEM_CLI
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/cli_run.hpp"
#include "io/temp_files.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/io/table.hpp"
#include "tandem/runtime/log.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

using test::CliRun;
using test::run_cli;

const std::string kAngles = "data/btk_plugingait/PiG_Motion3_FF_angles.csv";

// The bundled CLME preset recorded for `side` (as tandem fit clme writes it).
std::string clme_for(const test::TempDir& d, const std::string& side) {
  nlohmann::json j = nlohmann::json::parse(test::slurp(test::repo_path("params/clme/vallery2009_level.json")));
  j["prosthetic_side"] = side;
  return d.write("clme_" + side + ".json", j.dump(2));
}

// The first value of a column of the bundled angle CSV (deg).
double first_of(const std::string& column) { return io::read_table(test::repo_path(kAngles)).column(column)(0); }

TEST(ProstheticSideCli, ReplayAcceptsEverySpellingRecordsTheSideAndReplaysThatKnee) {
  test::TempDir d;
  const std::string base = "replay --params preset:fsm/default_knee --trial " + test::repo_path(kAngles);
  const double left0 = first_of("knee_flexion_l_deg"), right0 = first_of("knee_flexion_r_deg");
  ASSERT_GT(std::abs(left0 - right0), 1.0);  // the two knees differ at the start: the check below can fail
  int k = 0;
  for (const auto& [opt, side] : std::vector<std::pair<std::string, io::Side>>{{"left", io::Side::kLeft},
                                                                              {"LEFT", io::Side::kLeft},
                                                                              {"Left", io::Side::kLeft},
                                                                              {"l", io::Side::kLeft},
                                                                              {"L", io::Side::kLeft},
                                                                              {"right", io::Side::kRight},
                                                                              {"RIGHT", io::Side::kRight},
                                                                              {"r", io::Side::kRight},
                                                                              {"R", io::Side::kRight},
                                                                              {"", io::Side::kRight}}) {
    const std::string out = d.path("run" + std::to_string(k++));
    const CliRun r = run_cli(d, base + (opt.empty() ? "" : " --prosthetic-side " + opt) + " --out " + out);
    ASSERT_EQ(r.rc, 0) << opt << "\n" << r.err;
    const io::RunRecord rec = io::read_run(out);
    EXPECT_EQ(rec.prosthetic_side, side) << opt;
    EXPECT_EQ(rec.metrics.at("prosthetic_side_left"), side == io::Side::kLeft ? 1.0 : 0.0) << opt;
    // the ground truth is that leg's recorded knee
    EXPECT_NEAR(rec.column("knee_measured_deg")(0), side == io::Side::kLeft ? left0 : right0, 1e-5) << opt;
  }
}

TEST(ProstheticSideCli, EveryCommandRefusesOtherSpellingsWithExit2NamingTheAcceptedValues) {
  test::TempDir d;
  const std::vector<std::string> commands = {
      "replay --params preset:fsm/default_knee --trial data:" + kAngles.substr(5) + " --out " + d.path("o"),
      "sim --controller fsm --scenario recorded --out " + d.path("o"),
      "run --params preset:fsm/default_knee --duration 0.1 --virtual-clock --no-rt",
      "fit clme --trial data:btk_plugingait/PiG_Motion3_FF.c3d --subject a --map builtin:plugin_gait:V",
      "fit phase --c3d data:btk_plugingait/PiG_Motion3_FF.c3d",
      "eval --c3d data:btk_plugingait/PiG_Motion3_FF.c3d --out " + d.path("o"),
  };
  for (const std::string& c : commands) {
    const bool both_ok = c.rfind("fit", 0) == 0 || c.rfind("eval", 0) == 0;
    for (const std::string bad : {"x", "lef", "rightt", "sound", "any", "1"}) {
      const CliRun r = run_cli(d, c + " --prosthetic-side " + bad);
      EXPECT_EQ(r.rc, 2) << c << " --prosthetic-side " << bad << "\n" << r.err;
      EXPECT_NE(r.err.find("--prosthetic-side"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find(std::string("expected left or right (also l, r; any case)") + (both_ok ? ", or both" : "")),
                std::string::npos)
          << c << "\n" << r.err;
    }
    if (!both_ok) {
      const CliRun r = run_cli(d, c + " --prosthetic-side both");
      EXPECT_EQ(r.rc, 2) << c << "\n" << r.err;
    }
  }
  // the old option is gone
  EXPECT_EQ(run_cli(d, commands[0] + " --sound-side r").rc, 2);
  EXPECT_FALSE(std::filesystem::exists(d.path("o")));
}

TEST(ProstheticSideCli, ReplayRefusesAFileForTheOtherLegAndAFileWithoutTheFieldWorksForBoth) {
  test::TempDir d;
  const std::string left = clme_for(d, "left");
  const std::string trial = " --trial " + test::repo_path(kAngles);
  const CliRun no = run_cli(d, "replay --params " + left + trial + " --prosthetic-side right --out " + d.path("no"));
  EXPECT_EQ(no.rc, 1) << no.err;
  EXPECT_NE(no.err.find(left + ": field prosthetic_side: the file is for the left prosthetic side, not the right one "
                               "(--prosthetic-side right)"),
            std::string::npos)
      << no.err;
  EXPECT_FALSE(std::filesystem::exists(d.path("no")));
  // the default side is right: refused too
  EXPECT_EQ(run_cli(d, "replay --params " + left + trial + " --out " + d.path("no")).rc, 1);
  const CliRun yes = run_cli(d, "replay --params " + left + trial + " --prosthetic-side L --out " + d.path("yes"));
  ASSERT_EQ(yes.rc, 0) << yes.err;
  EXPECT_EQ(io::read_run(d.path("yes")).prosthetic_side, io::Side::kLeft);
  // "any" and no field: either side
  for (const std::string& p : {clme_for(d, "any"), std::string("preset:clme/vallery2009_level")})
    for (const char* s : {"left", "right"}) {
      const std::string out = d.path(std::string("ok_") + s + std::to_string(p.size()));
      const CliRun r = run_cli(d, "replay --params " + p + trial + " --prosthetic-side " + s + " --out " + out);
      EXPECT_EQ(r.rc, 0) << p << " " << s << "\n" << r.err;
      EXPECT_EQ(io::read_run(out).prosthetic_side, *io::parse_side(s));
    }
  // a manifest naming both sides: refused up front (half of its runs would be the other leg)
  const CliRun man = run_cli(d, "replay --params " + left + " --manifest data:schreiber2019_subset/manifest.json --out " +
                                    d.path("man"));
  EXPECT_NE(man.rc, 0);
  EXPECT_NE(man.err.find("the file is for the left prosthetic side"), std::string::npos) << man.err;
}

TEST(ProstheticSideCli, SimRecordsTheSimulatedLegAndRefusesAFileForTheOtherOne) {
  test::TempDir d;
  for (const char* s : {"left", "R"}) {
    const std::string out = d.path(std::string("sim_") + s);
    const CliRun r = run_cli(d, std::string("sim --controller fsm --scenario recorded --prosthetic-side ") + s + " --out " + out);
    ASSERT_EQ(r.rc, 0) << r.err;
    const io::RunRecord rec = io::read_run(out);
    const io::Side want = *io::parse_side(s);
    EXPECT_EQ(rec.prosthetic_side, want);
    EXPECT_EQ(rec.metrics.at("prosthetic_side_left"), want == io::Side::kLeft ? 1.0 : 0.0);
    // the recorded knee of the scenario is that leg's (the pre-roll holds the trial's first sample)
    EXPECT_NEAR(rec.column("knee_recorded_deg")(0),
                first_of(want == io::Side::kLeft ? "knee_flexion_l_deg" : "knee_flexion_r_deg"), 1e-4) << s;
  }
  const std::string left = clme_for(d, "left");
  const CliRun no = run_cli(d, "sim --params " + left + " --scenario recorded --out " + d.path("no"));
  EXPECT_EQ(no.rc, 1) << no.err;
  EXPECT_NE(no.err.find(left + ": field prosthetic_side: the file is for the left prosthetic side, not the right one"),
            std::string::npos)
      << no.err;
  EXPECT_FALSE(std::filesystem::exists(d.path("no")));
  EXPECT_EQ(run_cli(d, "sim --params " + left + " --scenario recorded --prosthetic-side left --out " + d.path("yes")).rc, 0);
}

TEST(ProstheticSideCli, RunRecordsTheSideInTheLogHeaderAndRefusesTheOtherLeg) {
  test::TempDir d;
  const std::string run = "run --params preset:fsm/default_knee --rate 100 --duration 0.3 --virtual-clock --no-rt";
  ASSERT_EQ(run_cli(d, run + " --prosthetic-side l --log " + d.path("left.tlog")).rc, 0);
  ASSERT_EQ(run_cli(d, run + " --log " + d.path("right.tlog")).rc, 0);
  EXPECT_EQ(runtime::log_prosthetic_side(runtime::read_log(d.path("left.tlog")).header), io::Side::kLeft);
  EXPECT_EQ(runtime::log_prosthetic_side(runtime::read_log(d.path("right.tlog")).header), io::Side::kRight);
  // the two legs' thighs differ: so do the logs' samples
  EXPECT_NE(runtime::read_log(d.path("left.tlog")).records[5].thigh_angle,
            runtime::read_log(d.path("right.tlog")).records[5].thigh_angle);
  // a replayed log for the other leg is refused; for its own leg it replays
  const std::string rep = "run --params preset:fsm/default_knee --backend replay --virtual-clock --no-rt --input ";
  const CliRun no = run_cli(d, rep + d.path("left.tlog"));
  EXPECT_EQ(no.rc, 1) << no.err;
  EXPECT_NE(no.err.find("the log was recorded for the left prosthetic side, not the right one"), std::string::npos) << no.err;
  EXPECT_EQ(run_cli(d, rep + d.path("left.tlog") + " --prosthetic-side LEFT").rc, 0);
  // --json names the side
  const CliRun j = run_cli(d, run + " --prosthetic-side left --json");
  ASSERT_EQ(j.rc, 0) << j.err;
  EXPECT_EQ(nlohmann::json::parse(j.out)["prosthetic_side"], "left");
  // a parameter file recorded for the other leg
  const std::string left = clme_for(d, "left");
  const CliRun p = run_cli(d, "run --params " + left + " --duration 0.1 --virtual-clock --no-rt");
  EXPECT_EQ(p.rc, 1) << p.err;
  EXPECT_NE(p.err.find(left + ": field prosthetic_side: the file is for the left prosthetic side"), std::string::npos)
      << p.err;
  EXPECT_EQ(run_cli(d, "run --params " + left + " --duration 0.1 --virtual-clock --no-rt --prosthetic-side left").rc, 0);
}

}  // namespace
}  // namespace tandem
#endif
