#include "tandem/sim/closed_loop.hpp"

#include <cmath>
#include <stdexcept>

#include "tandem/eval/metrics.hpp"
#include "tandem/fit/signal.hpp"

namespace tandem::sim {

namespace {
void require(bool c, const std::string& msg) {
  if (!c) throw std::invalid_argument("simulate: " + msg);
}
}  // namespace

SimResult simulate(Controller<double>& controller, const Scenario& sc, const SimConfig& cfg) {
  const Eigen::Index n = sc.t.size();
  require(n >= 3, "scenario '" + sc.name + "' has fewer than 3 samples");
  require(sc.thigh.size() == n, "thigh length differs from time");
  require(sc.human.rows() == n || sc.human.size() == 0, "human channels length differs from time");
  require(sc.human.cols() % 2 == 0 && sc.human.cols() / 2 <= kMaxHumanJoints, "human channels: expected 2n columns");
  require(sc.grf_y.size() == 0 || sc.grf_y.size() == n, "grf_y length differs from time");
  require(sc.knee_recorded.size() == 0 || sc.knee_recorded.size() == n, "knee_recorded length differs from time");
  require(sc.t.allFinite() && sc.thigh.allFinite() && sc.human.allFinite() && sc.grf_y.allFinite(),
          "non-finite value in the scenario");
  require(cfg.control_dt > 0 && cfg.substeps >= 1, "control_dt must be > 0 and substeps >= 1");
  const Eigen::VectorXd dphi = fit::derivative(sc.t, sc.thigh);  // throws on non-increasing time
  const Eigen::VectorXd ddphi = fit::derivative(sc.t, dphi);

  const double t0 = sc.t(0), t1 = sc.t(n - 1);
  const auto steps = static_cast<Eigen::Index>(std::floor((t1 - t0) / cfg.control_dt)) + 1;
  SimResult r;
  r.t.resize(steps);
  r.theta.resize(steps);
  r.dtheta.resize(steps);
  r.torque.resize(steps);
  r.ref_angle.resize(steps);
  r.ref_velocity.resize(steps);
  r.knee_recorded.resize(sc.knee_recorded.size() ? steps : 0);
  r.faults.resize(steps);

  Sensors sensors(cfg.sensors);
  controller.reset();
  PlantState x;
  x.theta = cfg.initial_knee;
  x.t = t0;
  const int nh = static_cast<int>(sc.human.cols() / 2);
  double torque = 0;
  const double h = cfg.control_dt / cfg.substeps;
  for (Eigen::Index k = 0; k < steps; ++k) {
    const double t = t0 + static_cast<double>(k) * cfg.control_dt;
    ThighMotion m;
    m.phi = eval::interpolate(sc.t, sc.thigh, t);
    m.dphi = eval::interpolate(sc.t, dphi, t);
    m.ddphi = eval::interpolate(sc.t, ddphi, t);
    m.grf_y = sc.grf_y.size() ? eval::interpolate(sc.t, sc.grf_y, t) : 0.0;
    // sensors -> controller (the same step() the device runs)
    Sample<double> in;
    in.t = t;
    in.seq = static_cast<std::uint32_t>(k);
    for (int j = 0; j < nh; ++j) {
      in.human_angle[j] = eval::interpolate(sc.t, Eigen::VectorXd(sc.human.col(j)), t);
      in.human_velocity[j] = eval::interpolate(sc.t, Eigen::VectorXd(sc.human.col(nh + j)), t);
    }
    in.thigh_angle = sensors.imu_thigh_angle(m.phi);
    in.load_fz = sensors.load_cell(m.grf_y);
    in.motor_angle = sensors.encoder_motor_angle(x.theta, cfg.actuator.transmission_ratio);
    in.motor_velocity = x.dtheta * cfg.actuator.transmission_ratio;
    const Command<double> c = controller.step(in);
    torque = c.torque;
    r.t(k) = t;
    r.theta(k) = x.theta;
    r.dtheta(k) = x.dtheta;
    r.torque(k) = torque;
    r.ref_angle(k) = c.ref_angle;
    r.ref_velocity(k) = c.ref_velocity;
    r.faults(k) = static_cast<int>(c.faults);
    if (r.knee_recorded.size()) r.knee_recorded(k) = eval::interpolate(sc.t, sc.knee_recorded, t);
    r.finite = r.finite && std::isfinite(torque) && std::isfinite(x.theta) && std::isfinite(x.dtheta);
    for (int s = 0; s < cfg.substeps; ++s) rk4_step(cfg.shank, cfg.actuator, cfg.stops, m, torque, h, x);
  }
  r.max_abs_torque = r.torque.cwiseAbs().maxCoeff();
  r.min_theta = r.theta.minCoeff();
  r.max_theta = r.theta.maxCoeff();
  r.ref_rmse = std::sqrt((r.theta - r.ref_angle).squaredNorm() / static_cast<double>(steps));
  if (r.knee_recorded.size())
    r.knee_rmse = std::sqrt((r.theta - r.knee_recorded).squaredNorm() / static_cast<double>(steps));
  return r;
}

}  // namespace tandem::sim
