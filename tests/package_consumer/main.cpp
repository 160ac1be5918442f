// A program outside the tandem tree that finds the installed package and runs one CLME step.
#include <tandem/core/joint_controller.hpp>

int main() {
  tandem::JointControllerParams<double> p;
  p.kp = 10.0;
  p.kd = 1.0;
  p.torque_limit = 5.0;
  if (!p.validate().ok()) return 1;
  std::uint32_t faults = 0;
  const double m = tandem::joint_torque(p, 0.1, 0.0, tandem::JointState<double>{0.0, 0.0}, faults);
  return (m > 0.99 && m < 1.01 && faults == 0) ? 0 : 2;
}
