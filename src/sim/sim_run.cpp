#include "tandem/sim/sim_run.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tandem/eval/metrics.hpp"
#include "tandem/fit/signal.hpp"

namespace tandem::sim {

namespace {
void require(bool c, const std::string& msg) {
  if (!c) throw std::invalid_argument("sim: " + msg);
}
constexpr double kR2D = 180.0 / kPi<double>;

// Linear interpolation of (t, x) on the uniform grid t0 + k dt (one pass, t increasing).
Eigen::VectorXd resample(const Eigen::VectorXd& t, const Eigen::VectorXd& x, double t0, double dt, Eigen::Index n) {
  Eigen::VectorXd y(n);
  Eigen::Index j = 0;
  const Eigen::Index m = t.size();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double q = t0 + static_cast<double>(k) * dt;
    while (j + 2 < m && t(j + 1) <= q) ++j;
    if (q <= t(0)) {
      y(k) = x(0);
    } else if (q >= t(m - 1)) {
      y(k) = x(m - 1);
    } else {
      const double a = (q - t(j)) / (t(j + 1) - t(j));
      y(k) = x(j) + a * (x(j + 1) - x(j));
    }
  }
  return y;
}
}  // namespace

ActuatorParams actuator_preset(double ratio) {
  ActuatorParams a;
  a.transmission_ratio = ratio;
  if (ratio == 50) {
    // MLCM paper (Sec. II-A): T-motor RI80 KV75 frameless motor, harmonic drive 50:1, ~110 N m
    // sustained. Rotor inertia, friction: assumptions (80 mm frameless rotor + wave generator).
    a.rotor_inertia = 6.0e-5;   // kg m^2 -> 0.15 kg m^2 at the joint
    a.viscous = 0.3;            // N m s/rad at the joint
    a.coulomb = 1.5;            // N m at the joint (harmonic drives have high no-load torque)
    a.torque_limit = 110;
  } else if (ratio == 91) {
    // CLME paper: planetary gear 91:1. Rotor: Maxon EC 30 class (assumption), friction assumed.
    a.rotor_inertia = 4.0e-6;   // kg m^2 -> 0.033 kg m^2 at the joint
    a.viscous = 0.2;
    a.coulomb = 1.0;
    a.torque_limit = 80;
  }
  return a;
}

SimTrace run_closed_loop(Controller<double>& ctl, SupervisedController<double>* sup, const Scenario& sc,
                         const SimConfig& cfg, const RunOptions& opt) {
  const Eigen::Index n_in = sc.t.size();
  require(n_in >= 3, "scenario '" + sc.name + "' has fewer than 3 samples");
  require(sc.thigh.size() == n_in, "thigh length differs from time");
  require(sc.human.rows() == n_in || sc.human.size() == 0, "human channels length differs from time");
  require(sc.human.cols() % 2 == 0 && sc.human.cols() / 2 <= kMaxHumanJoints, "human channels: expected 2n columns");
  for (const Eigen::VectorXd* v : {&sc.grf_y, &sc.grf_x, &sc.knee_recorded, &sc.speed})
    require(v->size() == 0 || v->size() == n_in, "a scenario channel's length differs from time");
  require(sc.t.allFinite() && sc.thigh.allFinite() && sc.human.allFinite() && sc.grf_y.allFinite() &&
              sc.grf_x.allFinite() && sc.knee_recorded.allFinite() && sc.speed.allFinite(),
          "non-finite value in the scenario");
  require(std::isfinite(cfg.control_dt) && cfg.control_dt > 0 && cfg.substeps >= 1,
          "control_dt must be > 0 and substeps >= 1");
  require(std::isfinite(opt.driver_timeout) && opt.driver_timeout >= 0, "driver_timeout must be >= 0");
  require(cfg.actuator.transmission_ratio != 0 && std::isfinite(cfg.actuator.transmission_ratio),
          "transmission ratio must be finite and non-zero");
  const Eigen::VectorXd dphi_in = fit::derivative(sc.t, sc.thigh);  // throws on non-increasing time
  const Eigen::VectorXd ddphi_in = fit::derivative(sc.t, dphi_in);

  const double t0 = sc.t(0), dt = cfg.control_dt;
  const auto steps = static_cast<Eigen::Index>(std::floor((sc.t(n_in - 1) - t0) / dt + 1e-9)) + 1;
  // The scenario on the control grid (linear interpolation; zero-order hold within a period).
  const Eigen::VectorXd phi = resample(sc.t, sc.thigh, t0, dt, steps);
  const Eigen::VectorXd dphi = resample(sc.t, dphi_in, t0, dt, steps);
  const Eigen::VectorXd ddphi = resample(sc.t, ddphi_in, t0, dt, steps);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(steps);
  const Eigen::VectorXd gy = sc.grf_y.size() ? resample(sc.t, sc.grf_y, t0, dt, steps) : zero;
  const Eigen::VectorXd gx = sc.grf_x.size() ? resample(sc.t, sc.grf_x, t0, dt, steps) : zero;
  const int nh = static_cast<int>(sc.human.cols() / 2);
  Eigen::MatrixXd hum(steps, 2 * nh);
  for (int j = 0; j < 2 * nh; ++j) hum.col(j) = resample(sc.t, sc.human.col(j), t0, dt, steps);

  SimTrace r;
  r.controller = ctl.name();
  r.control_dt = dt;
  for (Eigen::VectorXd* v : {&r.t, &r.theta, &r.dtheta, &r.torque, &r.ref_angle, &r.ref_velocity, &r.thigh,
                             &r.thigh_measured, &r.load, &r.load_measured, &r.est_speed, &r.period, &r.lag})
    v->resize(steps);
  for (Eigen::VectorXi* v : {&r.faults, &r.mode, &r.injected, &r.phase, &r.heel_strike, &r.stepped}) v->resize(steps);
  r.knee_recorded = sc.knee_recorded.size() ? resample(sc.t, sc.knee_recorded, t0, dt, steps) : Eigen::VectorXd();
  r.speed = sc.speed.size() ? resample(sc.t, sc.speed, t0, dt, steps) : Eigen::VectorXd();

  Sensors sensors(cfg.sensors);
  FaultInjector inj(opt.faults, dt, cfg.actuator.transmission_ratio);
  ctl.reset();
  if (sup) {
    // A powered-up device: supervisor_reset() keeps the last torque and the i^2 t estimate on purpose
    // (a reset must not make a hot motor look cold); a new simulation run starts from zero.
    static_cast<SupervisorVars<double>&>(sup->supervisor()) = SupervisorVars<double>{};
    sup->enable();
  }
  PlantState x;
  x.theta = cfg.initial_knee;
  x.t = t0;
  const double ratio = cfg.actuator.transmission_ratio;
  const double h = dt / cfg.substeps;
  double torque = 0, t_last_cmd = t0;
  Command<double> c;
  const Eigen::Index report_every = std::max<Eigen::Index>(1, steps / 100);
  for (Eigen::Index k = 0; k < steps; ++k) {
    const double t = t0 + static_cast<double>(k) * dt;
    ThighMotion m;
    m.phi = phi(k);
    m.dphi = dphi(k);
    m.ddphi = ddphi(k);
    if (cfg.load_at_recorded_knee && r.knee_recorded.size()) {
      m.knee_moment = knee_load_moment(gy(k), r.knee_recorded(k), cfg.shank.thigh_length, cfg.shank.length);
    } else {
      m.grf_y = gy(k);
      m.grf_x = gx(k);
    }
    Sample<double> in;
    in.t = t;
    in.seq = static_cast<std::uint32_t>(k);
    for (int j = 0; j < nh; ++j) {
      in.human_angle[j] = hum(k, j);
      in.human_velocity[j] = hum(k, nh + j);
    }
    in.thigh_angle = sensors.imu_thigh_angle(m.phi);
    in.load_fz = sensors.load_cell(gy(k));
    in.motor_angle = sensors.encoder_motor_angle(x.theta, ratio);
    in.motor_velocity = x.dtheta * ratio;
    const bool present = inj.apply(in, gy(k));
    if (present) {
      c = ctl.step(in);
      torque = c.torque;
      t_last_cmd = t;
    } else if (t - t_last_cmd > opt.driver_timeout) {
      torque = 0;  // the driver's watchdog
    }
    r.t(k) = t;
    r.theta(k) = x.theta;
    r.dtheta(k) = x.dtheta;
    r.torque(k) = torque;
    r.ref_angle(k) = c.ref_angle;
    r.ref_velocity(k) = c.ref_velocity;
    r.thigh(k) = m.phi;
    r.thigh_measured(k) = in.thigh_angle;
    r.load(k) = gy(k);
    r.load_measured(k) = in.load_fz;
    r.est_speed(k) = c.speed;
    r.period(k) = c.period;
    r.lag(k) = c.lag;
    r.faults(k) = present ? static_cast<int>(c.faults) : 0;
    r.mode(k) = sup ? static_cast<int>(sup->supervisor().mode) : -1;
    r.injected(k) = static_cast<int>(inj.active_mask(t));
    r.phase(k) = c.phase;
    r.heel_strike(k) = present && c.heel_strike ? 1 : 0;
    r.stepped(k) = present ? 1 : 0;
    for (int s = 0; s < cfg.substeps; ++s) rk4_step(cfg.shank, cfg.actuator, cfg.stops, m, torque, h, x);
    if (opt.progress && (k % report_every == 0)) opt.progress(static_cast<double>(k) / static_cast<double>(steps));
  }
  if (opt.progress) opt.progress(1.0);
  return r;
}

SimMetrics sim_metrics(const SimTrace& r, const Scenario& sc, const SimLimits& lim) {
  SimMetrics out;
  auto& v = out.values;
  const Eigen::Index n = r.t.size();
  require(n >= 2, "metrics: fewer than 2 steps");
  out.finite = r.theta.allFinite() && r.dtheta.allFinite() && r.torque.allFinite();
  const double max_abs = r.torque.cwiseAbs().maxCoeff();
  const double kmin = r.theta.minCoeff(), kmax = r.theta.maxCoeff();
  out.torque_within_limit = out.finite && max_abs <= lim.torque_limit + 1e-9;
  out.angle_within_limits =
      out.finite && kmin >= lim.angle_min - lim.angle_tolerance && kmax <= lim.angle_max + lim.angle_tolerance;
  v["steps"] = static_cast<double>(n);
  v["duration_s"] = r.t(n - 1) - r.t(0);
  v["finite"] = out.finite ? 1 : 0;
  v["max_abs_torque_nm"] = max_abs;
  v["rms_torque_nm"] = std::sqrt(r.torque.squaredNorm() / static_cast<double>(n));
  v["torque_limit_nm"] = lim.torque_limit;
  v["knee_min_deg"] = kmin * kR2D;
  v["knee_max_deg"] = kmax * kR2D;
  v["angle_min_deg"] = lim.angle_min * kR2D;
  v["angle_max_deg"] = lim.angle_max * kR2D;
  v["torque_within_limit"] = out.torque_within_limit ? 1 : 0;
  v["angle_within_limits"] = out.angle_within_limits ? 1 : 0;
  double work = 0;
  for (Eigen::Index k = 0; k < n; ++k) work += std::fabs(r.torque(k) * r.dtheta(k)) * r.control_dt;
  v["actuator_abs_work_j"] = work;

  // Tracking over the walking part.
  Eigen::Index k0 = 0;
  while (k0 < n && r.t(k0) < sc.walk_start) ++k0;
  const Eigen::Index m = n - k0;
  if (m >= 3 && out.finite) {
    const Eigen::VectorXd th = r.theta.tail(m), ref = r.ref_angle.tail(m);
    v["ref_rmse_deg"] = std::sqrt((th - ref).squaredNorm() / static_cast<double>(m)) * kR2D;
    if (r.knee_recorded.size() == n) {
      const Eigen::VectorXd rec = r.knee_recorded.tail(m);
      const eval::TrackingError e = eval::tracking_error(th, rec);
      v["knee_rmse_deg"] = e.rmse * kR2D;
      v["knee_correlation"] = e.correlation;
      v["knee_max_abs_error_deg"] = e.max_abs * kR2D;
      std::vector<eval::GaitEvent> ev;
      for (const auto& e2 : sc.events)
        ev.push_back({e2.t, e2.side, e2.heel_strike ? eval::GaitEvent::kHeelStrike : eval::GaitEvent::kToeOff});
      const auto cycles = eval::gait_cycles(ev, sc.prosthetic_side);
      if (!cycles.empty()) {
        const eval::PeakFlexionError pf = eval::peak_flexion_error(r.t, r.theta, r.knee_recorded, cycles);
        v["cycles"] = pf.cycles;
        v["peak_flexion_error_deg"] = pf.mean_peak_error * kR2D;
        v["peak_flexion_abs_error_deg"] = pf.mean_abs_peak_error * kR2D;
        v["peak_timing_error_pct"] = pf.mean_timing_error;
      }
    }
  }
  // Faults and the supervisor.
  FaultCounters fc;
  double faulted_time = 0;
  bool latched = false;
  for (Eigen::Index k = 0; k < n; ++k) {
    fc.record(static_cast<std::uint32_t>(r.faults(k)));
    if (r.mode(k) == static_cast<int>(SupervisorMode::kFaulted)) {
      faulted_time += r.control_dt;
      latched = true;
    }
  }
  out.faults = fc;
  v["faulty_step_fraction"] = static_cast<double>(fc.faulty_steps) / static_cast<double>(n);
  for (int b = 0; b < kFaultBitCount; ++b)
    if (fc.count[b]) v[std::string("fault_steps_") + fault_name(1u << b)] = fc.count[b];
  v["supervisor_latched"] = latched ? 1 : 0;
  v["supervisor_faulted_s"] = faulted_time;
  v["missing_samples"] = static_cast<double>((r.stepped.array() == 0).count());
  double hs_detected = 0, hs_expected = 0;
  for (Eigen::Index k = k0; k < n; ++k) hs_detected += r.heel_strike(k);
  for (const auto& e : sc.events)
    if (e.side == sc.prosthetic_side && e.heel_strike && e.t >= sc.walk_start) hs_expected += 1;
  v["heel_strikes_detected"] = hs_detected;
  v["heel_strikes_expected"] = hs_expected;
  return out;
}

std::vector<FaultOutcome> fault_outcomes(const SimTrace& f, const SimTrace& b, const std::vector<FaultSpec>& faults,
                                         const RecoveryOptions& o) {
  require(f.t.size() == b.t.size(), "fault outcomes: the faulted run and its baseline differ in length");
  std::vector<FaultOutcome> out;
  const Eigen::Index n = f.t.size();
  const auto hold = static_cast<Eigen::Index>(std::ceil(o.hold / f.control_dt));
  for (const FaultSpec& s : faults) {
    FaultOutcome oc;
    oc.spec = s.text;
    Eigen::Index k0 = 0;
    while (k0 < n && f.t(k0) < s.t0) ++k0;
    Eigen::Index k1 = k0;
    while (k1 < n && f.t(k1) < s.t1) ++k1;
    // recovery: the first step from k1 on where the knee stays within the band of the baseline and
    // the supervisor is not faulted for `hold`
    Eigen::Index rec = -1, run = 0;
    for (Eigen::Index k = k1; k < n; ++k) {
      const bool ok = std::isfinite(f.theta(k)) && std::fabs(f.theta(k) - b.theta(k)) <= o.band &&
                      f.mode(k) != static_cast<int>(SupervisorMode::kFaulted) &&
                      f.mode(k) != static_cast<int>(SupervisorMode::kEstop);
      run = ok ? run + 1 : 0;
      if (run > hold) {
        rec = k - hold;
        break;
      }
    }
    const Eigen::Index end = rec >= 0 ? std::max(rec, k1) : n;
    oc.knee_min = 1e9;
    oc.knee_max = -1e9;
    for (Eigen::Index k = k0; k < std::min(end + 1, n); ++k) {
      oc.max_abs_torque = std::max(oc.max_abs_torque, std::fabs(f.torque(k)));
      oc.knee_min = std::min(oc.knee_min, f.theta(k));
      oc.knee_max = std::max(oc.knee_max, f.theta(k));
      oc.faults_raised |= static_cast<std::uint32_t>(f.faults(k));
      if (f.mode(k) == static_cast<int>(SupervisorMode::kFaulted)) oc.latched = true;
    }
    if (k0 >= n) oc.knee_min = oc.knee_max = 0;
    oc.recovered = rec >= 0;
    oc.recovery_time = rec >= 0 ? std::max(0.0, f.t(rec) - s.t1) : -1.0;
    out.push_back(oc);
  }
  return out;
}

}  // namespace tandem::sim
