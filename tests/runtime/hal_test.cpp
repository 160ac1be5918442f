// A backend written outside the library (as a real device backend would be) plugs into the same
// path; a failed device read becomes NaN in the sample, which the supervised controller turns into
// a fault with a bounded, finite torque.
#include "tandem/runtime/hal.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tandem/runtime/runner.hpp"
#include "test_util.hpp"

namespace tandem::runtime {
namespace {

class FakeDevice final : public Backend {
 public:
  bool encoder_ok = true;
  double last_torque = 0;
  const char* name() const override { return "fake"; }
  bool begin_tick(double) override { return true; }
  Actuator& actuator() override { return act_; }
  JointEncoder& encoder() override { return enc_; }
  Imu& imu() override { return imu_; }
  LoadCell& load_cell() override { return load_; }
  HumanJoints& human() override { return human_; }
  FakeDevice() {
    act_.d = this;
    enc_.d = this;
  }

 private:
  struct A final : Actuator {
    FakeDevice* d = nullptr;
    void command(double tau) override { d->last_torque = tau; }
  } act_;
  struct E final : JointEncoder {
    FakeDevice* d = nullptr;
    bool read(double& a, double& v) override {
      a = 91 * 0.3;
      v = 0;
      return d->encoder_ok;
    }
  } enc_;
  struct I final : Imu {
    bool read(double& phi) override {
      phi = 0.1;
      return true;
    }
  } imu_;
  struct L final : LoadCell {
    bool read(double&) override { return false; }
  } load_;
  struct H final : HumanJoints {
    int read(double* a, double* v) override {
      a[0] = 0.1;
      a[1] = 0.3;
      v[0] = v[1] = 0;
      return 2;
    }
  } human_;
};

TEST(Hal, DefaultSampleAssemblyPutsNaNInChannelsWhoseReadFailed) {
  FakeDevice d;
  Sample<double> s = d.read_sample(0.5, 9);
  EXPECT_EQ(s.t, 0.5);
  EXPECT_EQ(s.seq, 9u);
  EXPECT_EQ(s.motor_angle, 91 * 0.3);
  EXPECT_EQ(s.thigh_angle, 0.1);
  EXPECT_TRUE(std::isnan(s.load_fz)) << "a failed load-cell read is NaN, never a silent 0";
  EXPECT_EQ(s.human_angle[1], 0.3);
  d.encoder_ok = false;
  s = d.read_sample(0.501, 10);
  EXPECT_TRUE(std::isnan(s.motor_angle));
  EXPECT_TRUE(std::isnan(s.motor_velocity));
}

TEST(Hal, FailedEncoderOnAnOutsideBackendGivesAFaultAndABoundedTorque) {
  auto stack = make_controller_stack(test::repo_path("params/clme/vallery2009_level.json"), 1000);
  stack->supervised.enable();
  FakeDevice d;
  std::uint32_t all = 0;
  for (std::uint32_t k = 0; k < 200; ++k) {
    d.encoder_ok = k < 100;
    const double t = 0.001 * k;
    d.begin_tick(t);
    const Command<double> c = stack->supervised.step(d.read_sample(t, k));
    d.actuator().command(c.torque);
    ASSERT_TRUE(std::isfinite(d.last_torque));
    ASSERT_LE(std::fabs(d.last_torque), 110.0);
    if (k >= 100) all |= c.faults;
  }
  EXPECT_NE(all & kFaultNonFiniteInput, 0u);
  EXPECT_EQ(stack->supervised.supervisor().mode, SupervisorMode::kFaulted) << "a persisting encoder loss latches";
}

}  // namespace
}  // namespace tandem::runtime
