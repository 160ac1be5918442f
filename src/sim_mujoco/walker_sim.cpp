// Level-2 closed loop: a controller drives the walker's prosthetic knee; trials and metrics.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "tandem/fit/signal.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/opensim.hpp"
#include "tandem/io/table.hpp"
#include "tandem/sim/walker.hpp"

namespace tandem::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require(bool c, const std::string& msg) {
  if (!c) throw std::invalid_argument("simulate_walker: " + msg);
}

std::string other_side(const std::string& p) {
  if (p == "l") return "r";
  if (p == "r") return "l";
  throw std::invalid_argument("walker trial: prosthetic side must be \"l\" or \"r\", got \"" + p + "\"");
}

// A recorded channel at time t and its derivative (both linearly interpolated); an empty channel is 0.
struct Channel {
  const Eigen::VectorXd* t = nullptr;
  Eigen::VectorXd x, dx;
  void set(const Eigen::VectorXd& time, const Eigen::VectorXd& v) {
    t = &time;
    x = v;
    if (v.size()) dx = fit::derivative(time, v);
  }
  double at(double q) const { return x.size() ? eval::interpolate(*t, x, q) : 0.0; }
  double rate(double q) const { return x.size() ? eval::interpolate(*t, dx, q) : 0.0; }
};

// Contact on/off per sample with a minimum duration: a change counts once the new state has lasted
// `min_samples`; the event is dated at the first sample of the new state.
void contact_events(const Eigen::VectorXd& t, const Eigen::VectorXd& f, double threshold, int min_samples, char side,
                    std::vector<eval::GaitEvent>& out) {
  const Eigen::Index n = f.size();
  if (n == 0) return;
  bool state = f(0) > threshold;
  Eigen::Index run_start = -1;
  for (Eigen::Index k = 1; k < n; ++k) {
    const bool raw = f(k) > threshold;
    if (raw == state) {
      run_start = -1;
      continue;
    }
    if (run_start < 0) run_start = k;
    if (k - run_start + 1 >= min_samples) {
      state = raw;
      eval::GaitEvent e;
      e.t = t(run_start);
      e.side = side;
      e.kind = raw ? eval::GaitEvent::kHeelStrike : eval::GaitEvent::kToeOff;
      out.push_back(e);
      run_start = -1;
    }
  }
}

void mean_peak(const Eigen::VectorXd& v, double& mean, double& peak) {
  mean = v.size() ? v.cwiseAbs().mean() : 0.0;
  peak = v.size() ? v.cwiseAbs().maxCoeff() : 0.0;
}

}  // namespace

WalkerTrial walker_trial_from_angles_csv(const std::string& path, const std::string& prosthetic) {
  const std::string sound = other_side(prosthetic);
  const io::Table tb = io::read_table(path);
  const double k = M_PI / 180;
  WalkerTrial tr;
  tr.name = path.substr(path.find_last_of('/') + 1);
  tr.t = tb.column("time_s");
  tr.sound_hip = tb.column("hip_flexion_" + sound + "_deg") * k;
  tr.sound_knee = tb.column("knee_flexion_" + sound + "_deg") * k;
  tr.prosthetic_hip = tb.column("hip_flexion_" + prosthetic + "_deg") * k;
  tr.prosthetic_knee = tb.column("knee_flexion_" + prosthetic + "_deg") * k;
  return tr;
}

WalkerTrial walker_trial_from_c3d(const std::string& path, const std::string& prosthetic) {
  const std::string sound = other_side(prosthetic);
  const io::C3dFile f = io::read_c3d(path);
  const io::Trial t = io::c3d_to_trial(f, io::plugin_gait_map(io::plugin_gait_suffix(f), false));
  auto side = [](const std::string& s) { return s == "l" ? io::Side::kLeft : io::Side::kRight; };
  WalkerTrial tr;
  tr.name = path.substr(path.find_last_of('/') + 1);
  tr.t = t.time;
  tr.sound_hip = t.get(io::Joint::kHip, side(sound)).values;
  tr.sound_knee = t.get(io::Joint::kKnee, side(sound)).values;
  tr.sound_ankle = t.get(io::Joint::kAnkle, side(sound)).values;
  tr.prosthetic_hip = t.get(io::Joint::kHip, side(prosthetic)).values;
  tr.prosthetic_knee = t.get(io::Joint::kKnee, side(prosthetic)).values;
  tr.prosthetic_ankle = t.get(io::Joint::kAnkle, side(prosthetic)).values;
  return tr;
}

WalkerTrial walker_trial_from_opensim_ik(const std::string& path, const std::string& prosthetic, double knee_sign) {
  const std::string sound = other_side(prosthetic);
  if (knee_sign != 1.0 && knee_sign != -1.0) throw std::invalid_argument("walker trial: knee_sign must be +1 or -1");
  const io::StorageFile f = io::read_storage(path);
  if (!f.has_in_degrees) throw std::invalid_argument(path + ": no inDegrees line");
  const double k = f.in_degrees ? M_PI / 180 : 1.0;
  const io::Table& tb = f.table;
  WalkerTrial tr;
  tr.name = path.substr(path.find_last_of('/') + 1);
  tr.t = tb.data.col(0);
  tr.sound_hip = tb.column("hip_flexion_" + sound) * k;
  tr.sound_knee = tb.column("knee_angle_" + sound) * (k * knee_sign);
  tr.sound_ankle = tb.column("ankle_angle_" + sound) * k;
  tr.prosthetic_hip = tb.column("hip_flexion_" + prosthetic) * k;
  tr.prosthetic_knee = tb.column("knee_angle_" + prosthetic) * (k * knee_sign);
  tr.prosthetic_ankle = tb.column("ankle_angle_" + prosthetic) * k;
  return tr;
}

WalkerResult simulate_walker(Controller<double>& controller, const WalkerTrial& tr, const WalkerConfig& cfg) {
  cfg.validate();
  const Eigen::Index n = tr.t.size();
  require(n >= 3, "trial '" + tr.name + "' has fewer than 3 samples");
  auto check = [&](const Eigen::VectorXd& v, const char* what, bool optional) {
    require((optional && v.size() == 0) || v.size() == n, std::string(what) + " length differs from time");
    require(v.allFinite(), std::string("non-finite value in ") + what);
  };
  check(tr.t, "t", false);
  check(tr.sound_hip, "sound_hip", false);
  check(tr.sound_knee, "sound_knee", false);
  check(tr.prosthetic_hip, "prosthetic_hip", false);
  check(tr.prosthetic_knee, "prosthetic_knee", false);
  check(tr.sound_ankle, "sound_ankle", true);
  check(tr.prosthetic_ankle, "prosthetic_ankle", true);

  Channel ch[kWalkerJoints];
  ch[kSoundHip].set(tr.t, tr.sound_hip);  // throws on non-increasing time
  ch[kSoundKnee].set(tr.t, tr.sound_knee);
  ch[kSoundAnkle].set(tr.t, tr.sound_ankle);
  ch[kProstheticHip].set(tr.t, tr.prosthetic_hip);
  ch[kProstheticKnee].set(tr.t, tr.prosthetic_knee);
  ch[kProstheticAnkle].set(tr.t, tr.prosthetic_ankle);

  Walker w(cfg);
  const double t0 = tr.t(0);
  const double length = tr.t(n - 1) - t0;
  const double duration = cfg.duration > 0 ? cfg.duration : length;
  const auto steps = static_cast<Eigen::Index>(std::floor(duration / cfg.timestep + 1e-9));
  require(steps >= 2, "duration shorter than two physics steps");
  require(duration <= 600, "more than 600 s to simulate (the series are kept in memory)");

  // Initial state: the recorded pose and joint velocities at t0, the pelvis upright at the height
  // that puts the lowest contact point on the ground, moving forward as fast as the lower foot moves
  // backward relative to the pelvis (no slip at the start).
  double q[kWalkerJoints] = {}, dq[kWalkerJoints] = {};
  for (int j = kSoundHip; j < kWalkerJoints; ++j) {
    q[j] = ch[j].at(t0);
    dq[j] = ch[j].rate(t0);
  }
  q[kRootZ] = 1.0;
  w.set_state(q, dq);
  double z0 = cfg.fixed_pelvis ? cfg.fixed_height : w.standing_height();
  double vx0 = 0;
  if (!cfg.fixed_pelvis) {
    q[kRootZ] = z0;
    w.set_state(q, dq);
    const WalkerState a = w.state();
    const int low = std::min(a.toe_height[0], a.heel_height[0]) < std::min(a.toe_height[1], a.heel_height[1]) ? 0 : 1;
    const double xa = a.heel_x[low];
    const double h = 0.01;
    double q2[kWalkerJoints];
    std::copy(q, q + kWalkerJoints, q2);
    for (int j = kSoundHip; j < kWalkerJoints; ++j) q2[j] = ch[j].at(t0 + h);
    w.set_state(q2, dq);
    vx0 = -(w.state().heel_x[low] - xa) / h;
    dq[kRootX] = std::isfinite(vx0) ? vx0 : 0.0;
    w.set_state(q, dq);
  }

  WalkerResult r;
  auto sz = [&](Eigen::VectorXd& v) { v.setZero(steps); };
  for (Eigen::VectorXd* v : {&r.t, &r.knee, &r.knee_velocity, &r.torque, &r.torque_command, &r.ref_angle, &r.ref_velocity,
                             &r.knee_recorded, &r.sound_hip, &r.sound_knee, &r.prosthetic_hip, &r.pelvis_x,
                             &r.pelvis_z, &r.pelvis_pitch, &r.support_fx, &r.support_fz, &r.support_my,
                             &r.contact_force[0], &r.contact_force[1], &r.toe_height[0], &r.toe_height[1],
                             &r.heel_x[0], &r.heel_x[1]})
    sz(*v);
  r.faults.setZero(steps);

  Sensors sensors(cfg.sensors);
  controller.reset();
  const double ratio = cfg.actuator.transmission_ratio;
  Command<double> cmd;
  double load = 0;  // contact force on the prosthetic foot, of the last computed step
  std::uint32_t seq = 0;
  bool finite = true;
  for (Eigen::Index k = 0; k < steps; ++k) {
    const double t = t0 + static_cast<double>(k) * cfg.timestep;
    const WalkerState s = w.state();
    if (k % cfg.control_every == 0) {
      // sensors -> controller, as the device: encoder, thigh IMU, load cell, sound-leg IMUs
      Sample<double> in;
      in.t = t;
      in.seq = seq++;
      for (std::size_t c = 0; c < cfg.human.size(); ++c) {
        const int j = cfg.human[c] == WalkerChannel::kSoundHip     ? kSoundHip
                      : cfg.human[c] == WalkerChannel::kSoundKnee  ? kSoundKnee
                      : cfg.human[c] == WalkerChannel::kSoundAnkle ? kSoundAnkle
                                                                   : kProstheticHip;
        in.human_angle[c] = sensors.imu_thigh_angle(s.q[j]);
        in.human_velocity[c] = s.dq[j];
      }
      const double thigh = s.q[kProstheticHip] + (cfg.thigh_inclination ? s.q[kRootPitch] : 0.0);
      in.thigh_angle = sensors.imu_thigh_angle(thigh);
      in.load_fz = sensors.load_cell(load);
      in.motor_angle = sensors.encoder_motor_angle(s.q[kProstheticKnee], ratio);
      in.motor_velocity = s.dq[kProstheticKnee] * ratio;
      cmd = controller.step(in);
    }
    WalkerTargets tg;
    for (int j = kSoundHip; j < kWalkerJoints; ++j) {
      tg.q[j] = ch[j].at(t);
      tg.dq[j] = ch[j].rate(t);
    }
    tg.q[kRootX] = cfg.support.speed * (t - t0);
    tg.dq[kRootX] = cfg.support.speed;
    tg.q[kRootZ] = z0;
    w.step(tg, cmd.torque);
    const WalkerState after = w.state();  // contact quantities of the state at time t
    load = after.contact_force[1];
    r.t(k) = t;
    r.knee(k) = s.q[kProstheticKnee];
    r.knee_velocity(k) = s.dq[kProstheticKnee];
    r.torque(k) = after.knee_torque;
    r.torque_command(k) = cmd.torque;
    r.ref_angle(k) = cmd.ref_angle;
    r.ref_velocity(k) = cmd.ref_velocity;
    r.knee_recorded(k) = tg.q[kProstheticKnee];
    r.sound_hip(k) = s.q[kSoundHip];
    r.sound_knee(k) = s.q[kSoundKnee];
    r.prosthetic_hip(k) = s.q[kProstheticHip];
    r.pelvis_x(k) = s.q[kRootX];
    r.pelvis_z(k) = s.q[kRootZ];
    r.pelvis_pitch(k) = s.q[kRootPitch];
    r.support_fx(k) = after.support_fx;
    r.support_fz(k) = after.support_fz;
    r.support_my(k) = after.support_my;
    for (int side = 0; side < 2; ++side) {
      r.contact_force[side](k) = after.contact_force[side];
      r.toe_height[side](k) = after.toe_height[side];
      r.heel_x[side](k) = after.heel_x[side];
    }
    r.faults(k) = static_cast<int>(cmd.faults);
    bool ok = std::isfinite(cmd.torque) && std::isfinite(cmd.ref_angle);
    for (int j = 0; j < kWalkerJoints; ++j) ok = ok && std::isfinite(after.q[j]) && std::isfinite(after.dq[j]);
    finite = finite && ok;
    if (!ok || w.warnings() > 0) {
      // MuJoCo resets a diverged state by itself; the run is over: keep what was simulated
      for (Eigen::VectorXd* v : {&r.t, &r.knee, &r.knee_velocity, &r.torque, &r.torque_command, &r.ref_angle, &r.ref_velocity,
                                 &r.knee_recorded, &r.sound_hip, &r.sound_knee, &r.prosthetic_hip, &r.pelvis_x,
                                 &r.pelvis_z, &r.pelvis_pitch, &r.support_fx, &r.support_fz, &r.support_my,
                                 &r.contact_force[0], &r.contact_force[1], &r.toe_height[0], &r.toe_height[1],
                                 &r.heel_x[0], &r.heel_x[1]})
        v->conservativeResize(k + 1);
      r.faults.conservativeResize(k + 1);
      finite = false;
      break;
    }
  }
  r.metrics = walker_metrics(r, cfg, w.total_mass() * 9.81);
  r.metrics.mujoco_warnings = w.warnings();
  r.metrics.finite = finite && r.metrics.mujoco_warnings == 0 && r.metrics.finite;
  // events (computed in walker_metrics as well; kept with the result for reports)
  const int min_samples = std::max(1, static_cast<int>(std::lround(0.03 / cfg.timestep)));
  contact_events(r.t, r.contact_force[0], cfg.contact_threshold, min_samples, 'S', r.events);
  contact_events(r.t, r.contact_force[1], cfg.contact_threshold, min_samples, 'P', r.events);
  std::stable_sort(r.events.begin(), r.events.end(),
                   [](const eval::GaitEvent& a, const eval::GaitEvent& b) { return a.t < b.t; });
  return r;
}

WalkerMetrics walker_metrics(const WalkerResult& r, const WalkerConfig& cfg, double body_weight) {
  WalkerMetrics m;
  const Eigen::Index n = r.t.size();
  if (n < 2) {
    m.finite = false;
    return m;
  }
  m.finite = r.knee.allFinite() && r.torque.allFinite() && r.torque_command.allFinite() && r.ref_angle.allFinite() &&
             r.pelvis_z.allFinite();
  m.max_abs_torque = r.torque.cwiseAbs().maxCoeff();
  m.max_abs_torque_command = r.torque_command.allFinite() ? r.torque_command.cwiseAbs().maxCoeff() : kNaN;
  m.min_knee = r.knee.minCoeff();
  m.max_knee = r.knee.maxCoeff();
  m.min_pelvis_height = r.pelvis_z.minCoeff();
  mean_peak(r.support_fx, m.support_fx_mean, m.support_fx_peak);
  mean_peak(r.support_fz, m.support_fz_mean, m.support_fz_peak);
  mean_peak(r.support_my, m.support_my_mean, m.support_my_peak);
  m.support_fz_body_weight = body_weight > 0 ? r.support_fz.mean() / body_weight : 0.0;
  if (!m.finite) return m;
  m.knee_vs_recorded = eval::tracking_error(r.knee, r.knee_recorded);
  m.knee_vs_reference = eval::tracking_error(r.knee, r.ref_angle);

  const int min_samples = std::max(1, static_cast<int>(std::lround(0.03 / cfg.timestep)));
  for (int side = 0; side < 2; ++side) {
    const char c = side == 0 ? 'S' : 'P';
    std::vector<eval::GaitEvent> ev;
    contact_events(r.t, r.contact_force[side], cfg.contact_threshold, min_samples, c, ev);
    m.stance_swing[side] = eval::stance_swing(ev, c);
    // swings: toe off -> next heel strike; toe clearance in the middle half of each
    m.min_toe_clearance[side] = kNaN;
    for (std::size_t i = 0; i + 1 < ev.size(); ++i) {
      if (ev[i].kind != eval::GaitEvent::kToeOff || ev[i + 1].kind != eval::GaitEvent::kHeelStrike) continue;
      const double a = ev[i].t, b = ev[i + 1].t, d = b - a;
      for (Eigen::Index k = 0; k < n; ++k) {
        if (r.t(k) < a + 0.25 * d || r.t(k) > a + 0.75 * d) continue;
        const double h = r.toe_height[side](k);
        if (std::isnan(m.min_toe_clearance[side]) || h < m.min_toe_clearance[side]) m.min_toe_clearance[side] = h;
      }
    }
    m.stride_length[side] = eval::stride_lengths(r.t, r.heel_x[side], eval::gait_cycles(ev, c));
    double sum = 0;
    for (double x : m.stride_length[side]) sum += x;
    m.mean_stride_length[side] =
        m.stride_length[side].empty() ? kNaN : sum / static_cast<double>(m.stride_length[side].size());
  }
  return m;
}

}  // namespace tandem::sim
