// A program outside the tandem tree that finds the installed package and runs the supervised CLME
// preset from the install's share/tandem (tandem_DATA_DIR of the package), as the README shows.
#include <cmath>
#include <cstdio>
#include <string>

#include <tandem/core/joint_controller.hpp>
#include <tandem/runtime/runner.hpp>

int main() {
  // the plain joint controller: 10 N m/rad x 0.1 rad
  tandem::JointControllerParams<double> p;
  p.kp = 10.0;
  p.kd = 1.0;
  p.torque_limit = 5.0;
  if (!p.validate().ok()) return 1;
  std::uint32_t faults = 0;
  const double m = tandem::joint_torque(p, 0.1, 0.0, tandem::JointState<double>{0.0, 0.0}, faults);
  if (!(m > 0.99 && m < 1.01 && faults == 0)) return 2;

  // the README's example: a preset behind its supervisor, 1 kHz
  auto stack = tandem::runtime::make_controller_stack(std::string(TANDEM_DATA_DIR) + "/params/clme/vallery2009_level.json",
                                                      1000.0);
  stack->supervised.enable();  // soft start
  double first = 0, peak = 0;
  for (std::uint32_t k = 0; k < 2000; ++k) {
    tandem::Sample<double> s;
    s.t = k * 0.001;
    s.seq = k;
    s.human_angle[0] = 0.3 * std::sin(6.28 * s.t);  // sound hip, rad
    s.human_angle[1] = 0.5 - 0.5 * std::cos(6.28 * s.t);  // sound knee
    s.human_velocity[0] = 0.3 * 6.28 * std::cos(6.28 * s.t);
    s.human_velocity[1] = 0.5 * 6.28 * std::sin(6.28 * s.t);
    s.motor_angle = 0;  // knee at 0 rad (motor side)
    const tandem::Command<double> c = stack->supervised.step(s);
    if (!std::isfinite(c.torque)) return 3;
    if (k == 0) first = std::abs(c.torque);
    peak = std::max(peak, std::abs(c.torque));
  }
  std::printf("first step %.3f N m, peak %.3f N m (limit %.1f)\n", first, peak, stack->supervisor_params.torque_limit);
  // the soft start and the rate limit keep the first step small; the limit holds throughout
  if (!(first < 1.0 && peak <= stack->supervisor_params.torque_limit + 1e-9 && peak > 0)) return 4;
  return 0;
}
