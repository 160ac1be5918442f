// `tandem run --backend can` end to end through the program: the virtual interface with the simulated
// AK80-9 (exit 0, the can summary), an injected lost reply (exit 5, the fault named), and a real
// interface on a kernel without SocketCAN (exit 1, one clear line on stderr).
#ifdef TANDEM_CLI
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/cli_run.hpp"
#include "tandem/runtime/socketcan.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

using test::CliRun;

/// `tandem run ARGS`, its output captured in the test's temporary folder.
CliRun run_cli(const std::string& args) { return test::run_cli(test::test_temp_dir().string(), "run " + args); }

const std::string kArgs = "--backend can --iface virtual --virtual-clock --duration 1.5 --params " +
                          test::repo_path("params/clme/vallery2009_level_ak80-9.json") + " --trial " +
                          test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");

TEST(RunCanCli, VirtualInterfaceRunsCleanly) {
  const CliRun r = run_cli(kArgs);
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("on can, 1000.0 Hz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("can: virtual, AK80-9 id 1, MIT mode"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 missed, 0 late"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("can: device faults: none"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("exit-motor-mode sent and answered"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("final mode disabled"), std::string::npos) << "faded out: " << r.out;
}

TEST(RunCanCli, InjectedLostReplyExitsWithFiveAndNamesTheFault) {
  const CliRun r = run_cli(kArgs + " --inject lost-reply@1.2 --json");
  EXPECT_EQ(r.rc, 5) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["can"]["device_faults"], nlohmann::json::array({"reply_missing"}));
  EXPECT_EQ(j["can"]["first_fault_t"], 1.2);
  EXPECT_EQ(j["final_supervisor_mode"], "faulted");
  EXPECT_EQ(j["can"]["shutdown_sent"], true);
}

TEST(RunCanCli, SigintFadesOutThenSendsZeroTorqueAndExitMotorMode) {
  // the real clock, interrupted by SIGINT after 0.5 s: the run fades out and shuts the motor down
  const std::string o = test::temp_path("sig_out.txt"), e = test::temp_path("sig_err.txt");
  const std::string cmd = std::string(TANDEM_CLI) + " run --backend can --iface virtual --no-rt --duration 30 --params " +
                          test::repo_path("params/clme/vallery2009_level_ak80-9.json") + " --trial " +
                          test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv") + " >" + o + " 2>" + e +
                          " & p=$!; sleep 0.5; kill -INT $p; wait $p";
  const int st = std::system(("sh -c '" + cmd + "'").c_str());
  ASSERT_TRUE(WIFEXITED(st));
  const std::string out = test::slurp(o), err = test::slurp(e);
  EXPECT_EQ(WEXITSTATUS(st), 0) << err;
  EXPECT_NE(err.find("interrupted after"), std::string::npos) << err;
  EXPECT_NE(out.find("final mode disabled"), std::string::npos) << out;
  EXPECT_NE(out.find("exit-motor-mode sent and answered"), std::string::npos) << out;
}

TEST(RunCanCli, BadOptionsAndAMissingKernelAreOneClearLine) {
  CliRun r = run_cli(kArgs + " --inject smoke@1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("unknown kind 'smoke'"), std::string::npos) << r.err;
  r = run_cli(kArgs + " --motor AK99-1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("unknown motor 'AK99-1'"), std::string::npos) << r.err;
  // the paper preset's 91:1 cannot work with an AK80-9: its velocity feedback would saturate
  r = run_cli("--backend can --iface virtual --virtual-clock --duration 0.1 --params " +
              test::repo_path("params/clme/vallery2009_level.json"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("velocity feedback would saturate"), std::string::npos) << r.err;
  std::string why;
  if (runtime::socketcan_available(&why)) GTEST_SKIP() << "this kernel has SocketCAN: the missing-kernel message is not shown";
  r = run_cli("--backend can --iface can0 --duration 0.1 --params " +
              test::repo_path("params/clme/vallery2009_level_ak80-9.json"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("SocketCAN is not available"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace tandem
#endif
