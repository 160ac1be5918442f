// The runtime's safety rules (docs/runtime.md): the control rate is checked everywhere it enters
// (make_controller_stack, the C ABI, `tandem run`, `tandem sim`) against the bounds and the
// parameter file's declared rate; a controller without an explicit supervisor never gets a torque
// limit above its own file's; the C ABI takes a supervisor file; a reset never clears an estop.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

#include "tandem/capi/tandem.h"
#include "tandem/io/errors.hpp"
#include "tandem/runtime/runner.hpp"
#include "test_util.hpp"

namespace tandem::runtime {
namespace {

const std::string kClme = "params/clme/vallery2009_level.json";
const std::string kMlcm = "params/mlcm/lv2024_subject1.json";
const std::string kFsm = "params/fsm/default_knee.json";
const std::string kClmeSup = "params/supervisor/vallery2009_knee.json";
const std::string kLvSup = "params/supervisor/lv2024_knee.json";

std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(RateRules, TheStackRefusesAbsurdRatesAndRatesOutsideTheFile) {
  for (const double r : {0.1, 1e-300, 1e300, 0.0, -1000.0, std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::infinity()}) {
    const std::string m = error_of([&] { (void)make_controller_stack(test::repo_path(kClme), r); });
    EXPECT_NE(m.find("rate: expected a finite rate in 10..10000 Hz"), std::string::npos) << r << ": " << m;
  }
  // MLCM is a 100 Hz design (paper 2): 1 kHz is refused, naming the file and its rate
  const std::string m = error_of([&] { (void)make_controller_stack(test::repo_path(kMlcm), 1000); });
  EXPECT_NE(m.find(test::repo_path(kMlcm) + ": rate 1000 Hz is outside the rates this file was designed for: 100 Hz"),
            std::string::npos) << m;
  EXPECT_NO_THROW((void)make_controller_stack(test::repo_path(kMlcm), 100));
  EXPECT_NO_THROW((void)make_controller_stack(test::repo_path(kFsm), 100));
  auto st = make_controller_stack(test::repo_path(kClme), 1000);
  EXPECT_EQ(st->supervisor_params.nominal_dt, 0.001);
  // a declared range admits other rates
  std::ifstream f(test::repo_path(kClme));
  nlohmann::json j = nlohmann::json::parse(f);
  j["control_rate_range"] = {500, 2000};
  const std::string wide = test::temp_path("clme_wide.json");
  std::ofstream(wide) << j.dump(2);
  EXPECT_EQ(make_controller_stack(wide, 500)->supervisor_params.nominal_dt, 0.002);
  EXPECT_NE(error_of([&] { (void)make_controller_stack(wide, 400); }).find("500..2000 Hz (field control_rate_range)"),
            std::string::npos);
}

TEST(SupervisorRules, WithoutASupervisorFileTheControllersOwnLimitIsTheLimit) {
  // CLME's position controller saturates at 40 N m (the preset): its supervisor never allows more
  auto clme = make_controller_stack(test::repo_path(kClme), 1000);
  EXPECT_EQ(clme->supervisor_params.torque_limit, 40.0);
  EXPECT_EQ(clme->supervisor_params.gear_ratio, 91.0);
  EXPECT_LE(clme->supervisor_params.safe_torque_limit, 40.0);
  // MLCM and FSM: paper 2's 110 N m, which is also the default
  EXPECT_EQ(make_controller_stack(test::repo_path(kMlcm), 100)->supervisor_params.torque_limit, 110.0);
  EXPECT_EQ(make_controller_stack(test::repo_path(kFsm), 100)->supervisor_params.torque_limit, 110.0);
  // a lower limit in the controller's file lowers the supervisor's, and its safe-state cap
  std::ifstream f(test::repo_path(kFsm));
  nlohmann::json j = nlohmann::json::parse(f);
  j["controller"]["torque_limit"] = 15;
  const std::string low = test::temp_path("fsm_15nm.json");
  std::ofstream(low) << j.dump(2);
  auto fsm = make_controller_stack(low, 100);
  EXPECT_EQ(fsm->supervisor_params.torque_limit, 15.0);
  EXPECT_EQ(fsm->supervisor_params.safe_torque_limit, 15.0);
  // an explicit supervisor file is used as given
  EXPECT_EQ(make_controller_stack(test::repo_path(kClme), 1000, test::repo_path(kClmeSup))->supervisor_params.current_peak,
            10.0);
}

tandem_sample capi_sample(unsigned k, double rate, double gear, double angle = 0.6, double velocity = 0.0) {
  tandem_sample s;
  std::memset(&s, 0, sizeof(s));
  s.t = k / rate;
  s.seq = k;
  s.human_angle[0] = 0.2;
  s.human_angle[1] = 0.3;
  s.motor_angle = gear * angle;
  s.motor_velocity = gear * velocity;
  return s;
}

// A 25 rad/s encoder velocity (above the 10 rad/s limit, below the 30 rad/s plausibility bound)
// makes the supervisor brake: -5 N m s/rad x 15 rad/s = -75 N m, capped at the limit, which for
// CLME without a supervisor file is the controller's 40 N m (and 40 N m with the CLME knee file).
TEST(CApiRules, TheVelocityBrakeOfTheClmePresetStaysWithinItsOwnLimit) {
  const std::string params = test::repo_path(kClme), sup = test::repo_path(kClmeSup);
  for (const char* s : {static_cast<const char*>(nullptr), sup.c_str()}) {
    tandem_controller* c = tandem_create_with_supervisor(params.c_str(), s, 1000);
    ASSERT_NE(c, nullptr) << tandem_last_error();
    tandem_enable(c);
    tandem_command out;
    unsigned k = 0;
    for (; k < 1100; ++k) {  // at rest until the 1 s soft start is over
      tandem_sample x = capi_sample(k, 1000, 91, 0.2);
      ASSERT_EQ(tandem_step(c, &x, &out), 0);
    }
    ASSERT_EQ(out.supervisor_mode, 2);
    // the joint accelerates at 5000 rad/s^2 (plausible) to 25 rad/s and keeps that speed for 55 ms
    double angle = 0.2, velocity = 0, max_abs = 0;
    bool braked = false;
    for (int i = 0; i < 60; ++i, ++k) {
      velocity = std::min(25.0, velocity + 5.0);
      angle += velocity * 0.001;
      tandem_sample x = capi_sample(k, 1000, 91, angle, velocity);
      ASSERT_EQ(tandem_step(c, &x, &out), 0);
      max_abs = std::max(max_abs, std::fabs(out.torque));
      braked = braked || (out.faults & kFaultVelocityLimit);
      ASSERT_EQ(out.faults & kFaultSensorJump, 0u) << i;
    }
    EXPECT_TRUE(braked);
    EXPECT_LE(max_abs, 40.0 + 1e-9) << (s ? s : "no supervisor file");
    EXPECT_GT(max_abs, 39.0) << "the brake saturates at the limit";
    tandem_destroy(c);
  }
}

TEST(CApiRules, CreateWithSupervisorChecksTheFileAndTheRate) {
  EXPECT_EQ(tandem_abi_version(), 3);
  const std::string params = test::repo_path(kClme);
  // the paper-2 supervisor has the wrong gear ratio for CLME's 91:1 drive
  EXPECT_EQ(tandem_create_with_supervisor(params.c_str(), test::repo_path(kLvSup).c_str(), 1000), nullptr);
  EXPECT_NE(std::string(tandem_last_error()).find("field supervisor.gear_ratio: expected the controller's transmission ratio"),
            std::string::npos) << tandem_last_error();
  EXPECT_EQ(tandem_create_with_supervisor(params.c_str(), "/nonexistent_supervisor.json", 1000), nullptr);
  EXPECT_NE(std::string(tandem_last_error()).find("/nonexistent_supervisor.json"), std::string::npos);
  for (const double r : {0.1, 1e-300, 1e300, 500.0}) {
    EXPECT_EQ(tandem_create(params.c_str(), r), nullptr) << r;
    EXPECT_NE(std::string(tandem_last_error()).find("tandem_create: "), std::string::npos) << tandem_last_error();
    EXPECT_NE(std::string(tandem_last_error()).find("rate"), std::string::npos) << tandem_last_error();
  }
  const std::string mlcm = test::repo_path(kMlcm);
  EXPECT_EQ(tandem_create(mlcm.c_str(), 1000), nullptr);
  EXPECT_NE(std::string(tandem_last_error()).find("100 Hz"), std::string::npos) << tandem_last_error();
  tandem_controller* c = tandem_create_with_supervisor(params.c_str(), "", 1000);  // "" = no file
  ASSERT_NE(c, nullptr) << tandem_last_error();
  tandem_destroy(c);
}

// tandem_reset() keeps a latched estop: the release and tandem_request_clear() end it.
TEST(CApiRules, ResetNeverClearsAnEstop) {
  const std::string params = test::repo_path(kClme);
  tandem_controller* c = tandem_create(params.c_str(), 1000);
  ASSERT_NE(c, nullptr) << tandem_last_error();
  tandem_enable(c);
  tandem_command out;
  unsigned k = 0;
  for (; k < 100; ++k) {
    tandem_sample s = capi_sample(k, 1000, 91);
    ASSERT_EQ(tandem_step(c, &s, &out), 0);
  }
  tandem_sample s = capi_sample(k++, 1000, 91);
  s.estop = 1;
  ASSERT_EQ(tandem_step(c, &s, &out), 0);
  EXPECT_EQ(out.supervisor_mode, 5);
  EXPECT_EQ(out.torque, 0.0);
  tandem_reset(c);
  tandem_enable(c);
  for (int i = 0; i < 500; ++i) {  // released, reset, enabled: still the estop, zero torque
    s = capi_sample(k++, 1000, 91);
    ASSERT_EQ(tandem_step(c, &s, &out), 0);
    ASSERT_EQ(out.supervisor_mode, 5) << i;
    ASSERT_EQ(out.torque, 0.0) << i;
  }
  tandem_request_clear(c);
  s = capi_sample(k++, 1000, 91);
  ASSERT_EQ(tandem_step(c, &s, &out), 0);
  EXPECT_EQ(out.supervisor_mode, 0);  // cleared: disabled until enabled again
  tandem_destroy(c);
}

#ifdef TANDEM_CLI
int run_cli(const std::string& args, std::string* err = nullptr) {
  const std::string e = test::temp_path("cli_err.txt");
  const std::string cmd = std::string(TANDEM_CLI) + " " + args + " > " + test::temp_path("cli_out.txt") + " 2> " + e;
  const int rc = std::system(cmd.c_str());
  std::ifstream f(e);
  const std::string text((std::istreambuf_iterator<char>(f)), {});
  if (err) *err = text;
  // a refused value is an error message and an exit status, never a crash
  EXPECT_TRUE(WIFEXITED(rc)) << cmd << "\n" << text;
  EXPECT_EQ(text.find("terminate called"), std::string::npos) << cmd << "\n" << text;
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(RunCliRules, TheDefaultRateIsTheFilesAndOthersAreRefused) {
  const std::string mlcm = test::repo_path(kMlcm);
  const std::string log = test::temp_path("mlcm.tlog");
  // no --rate: the file's 100 Hz (MLCM's delay line is sized for it)
  ASSERT_EQ(run_cli("run --params " + mlcm + " --duration 5 --virtual-clock --json --log " + log), 0);
  std::ifstream f(test::temp_path("cli_out.txt"));
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["rate_hz"].get<double>(), 100.0);
  EXPECT_EQ(j["steps"].get<int>(), 500);
  std::string err;
  EXPECT_NE(run_cli("run --params " + mlcm + " --rate 1000 --duration 1 --virtual-clock", &err), 0);
  EXPECT_NE(err.find("rate 1000 Hz is outside the rates this file was designed for: 100 Hz"), std::string::npos) << err;
  for (const char* bad : {"0", "-100", "nan", "1e300", "0.1"}) {
    EXPECT_NE(run_cli("run --params " + mlcm + " --rate " + bad + " --duration 1 --virtual-clock", &err), 0) << bad;
    EXPECT_NE(err.find("--rate: expected a finite control rate in 10..10000 Hz"), std::string::npos) << bad << ": " << err;
  }
}

TEST(SimCliRules, AGivenRateIsCheckedNeverReplacedByTheDefault) {
  std::string err;
  for (const char* bad : {"0", "-100", "nan", "inf"}) {
    EXPECT_NE(run_cli("sim --controller fsm --scenario recorded --no-progress --out " + test::temp_path("simrun") + " --rate " + bad, &err),
              0)
        << bad;
    EXPECT_NE(err.find("--rate: expected a finite control rate in 10..10000 Hz"), std::string::npos) << bad << ": " << err;
  }
  EXPECT_NE(run_cli("sim --controller fsm --scenario recorded --no-progress --out " + test::temp_path("simrun") + " --rate 1000", &err), 0);
  EXPECT_NE(err.find("--rate 1000 Hz is outside the rates this file was designed for: 100 Hz"), std::string::npos) << err;
}
#endif

}  // namespace
}  // namespace tandem::runtime
