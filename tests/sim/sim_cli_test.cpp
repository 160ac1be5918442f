// `tandem sim` end to end: a run directory that io::read_run reads back, JSON metrics, and one clear
// error line with a non-zero exit (and nothing written) on bad options.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tandem/io/run_record.hpp"
#include "test_util.hpp"

#ifdef TANDEM_CLI
namespace tandem {
namespace {

// Per-test names: ctest runs the tests of this file in parallel processes.
std::string tmpdir(const std::string& name) {
  const auto p = test::test_temp_dir() / name;
  std::filesystem::remove_all(p);
  return p.string();
}

std::string slurp(const std::string& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

int run(const std::string& args, std::string& out, std::string& err) {
  const std::string o = tmpdir("stdout.txt"), e = tmpdir("stderr.txt");
  const int rc = std::system((std::string(TANDEM_CLI) + " sim " + args + " > " + o + " 2> " + e).c_str());
  out = slurp(o);
  err = slurp(e);
  return rc;
}

TEST(SimCli, WritesARunDirectoryAndJsonMetrics) {
  const std::string dir = tmpdir("fsm");
  std::string out, err;
  ASSERT_EQ(run("--controller fsm --scenario recorded --fault missed_heel_strike@3-4 --seed 3 --json --out " + dir, out,
                err),
            0)
      << err;
  EXPECT_NE(out.find("\"max_abs_torque_nm\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"recovery_time_s\""), std::string::npos) << out;
  const io::RunRecord r = io::read_run(dir);
  EXPECT_EQ(r.kind, "sim");
  EXPECT_EQ(r.controller, "fsm");
  EXPECT_EQ(r.input, "PiG_Motion3_FF_angles");
  for (const char* c : {"knee_measured_deg", "knee_recorded_deg", "ref_angle_deg", "ref_velocity_degps", "torque_nm",
                        "faults", "supervisor_mode", "fault_injected"})
    EXPECT_GE(r.column_index(c), 0) << c;
  EXPECT_EQ(r.series.rows(), 493);  // 2 s pre-roll + 2.92 s of the trial, 100 Hz (FSM rate)
  EXPECT_LE(r.column("torque_nm").cwiseAbs().maxCoeff(), 110.0);
  EXPECT_EQ(r.metrics.at("fault1_faults_raised") >= 0, true);
  EXPECT_NE(r.command.find("sim"), std::string::npos);
  EXPECT_EQ(r.events.size(), 12u);
  EXPECT_EQ(r.metrics.at("prosthetic_side_left"), 0.0);  // the report cycles on the right (prosthetic) side
}

TEST(SimCli, BadOptionsGiveOneErrorLineAndWriteNothing) {
  struct Bad {
    const char* args;
    const char* says;
  };
  const std::string fsm_file = "--controller mlcm --params " + test::repo_path("params/fsm/default_knee.json");
  for (const Bad& b : {Bad{"--controller fsm --fault glitch@1-2", "unknown kind 'glitch'"},
                       Bad{"--controller fsm --level 3", "--level must be 1 or 2"},
#ifdef TANDEM_HAVE_MUJOCO
                       Bad{"--controller fsm --level 2 --scenario ramp", "follows a recorded trial"},
                       Bad{"--controller fsm --level 2 --fault nan:knee@1-2", "--level 1 only"},
#else
                       Bad{"--controller fsm --level 2", "not built"},
#endif
                       Bad{"--controller fsm --scenario sprint", "unknown scenario 'sprint'"},
                       Bad{fsm_file.c_str(), "'fsm' parameter file"},
                       Bad{"--controller fsm --fault nan:knee@100-101", "starts after the scenario ends"}}) {
    const std::string dir = tmpdir("bad");
    std::string out, err;
    EXPECT_NE(run(std::string(b.args) + " --out " + dir, out, err), 0) << b.args;
    EXPECT_NE(err.find(b.says), std::string::npos) << b.args << ": " << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_FALSE(std::filesystem::exists(dir)) << b.args;
  }
}

#ifdef TANDEM_HAVE_MUJOCO
TEST(SimCli, LevelTwoRunsTheWalkerOnTheRecordedTrialAndReportsTheSupport) {
  const std::string dir = tmpdir("walker_fsm");
  std::string out, err;
  ASSERT_EQ(run("--controller fsm --level 2 --scenario recorded --json --out " + dir, out, err), 0) << err;
  const io::RunRecord r = io::read_run(dir);
  EXPECT_EQ(r.kind, "sim");
  EXPECT_EQ(r.controller, "fsm");
  // physics at 1 ms over the 2.92 s trial; the FSM at its 100 Hz
  EXPECT_NEAR(static_cast<double>(r.series.rows()), 2920.0, 2.0);
  for (const char* c : {"knee_measured_deg", "knee_recorded_deg", "torque_command_nm", "support_fz_n", "toe_height_prosthetic_m"})
    EXPECT_GE(r.column_index(c), 0) << c;
  // the commands keep the supervisor's torque limit; the support the walker needed is in the metrics
  EXPECT_LE(r.column("torque_command_nm").cwiseAbs().maxCoeff(), r.metrics.at("torque_limit_nm") + 1e-9);
  EXPECT_GT(r.metrics.at("support_fz_mean_n"), 0.0);
  EXPECT_EQ(r.metrics.at("finite"), 1.0);
  EXPECT_FALSE(r.events.empty());
  EXPECT_NE(out.find("\"support_fz_body_weight\""), std::string::npos) << out;
}
#endif

}  // namespace
}  // namespace tandem
#endif
