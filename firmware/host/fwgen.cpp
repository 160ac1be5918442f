// tandem_fwgen: writes the firmware's data source (fw_table.hpp) from parameter files and a recorded
// gait file, on the host, so the target needs no file I/O and no JSON parser.
//
//   tandem_fwgen --out fw_data.cpp --input angles.csv [--events events.csv] [--load-profile GRF.txt
//                [--load-stance K]] [--root DIR] [--samples N] [ctrl.json[+supervisor.json] ...]
//
// The parameters are read by the normal loaders (tandem::io::load_clme<float>, load_mlcm, load_fsm,
// load_phase, load_supervisor: validated, SI, float, configured) and every field is written as a hex-float
// literal (exact), including the fields configure() derives (the target then runs no configure();
// with TANDEM_FW_CONFIGURE_ON_TARGET=1 it runs configure() instead; docs/firmware.md).
// "ctrl.json+supervisor.json": the controller behind a SupervisedController (enabled after reset).
//
// Input stream (SI): sound side = left (hip_flexion_l_deg, knee_flexion_l_deg), velocities by central
// differences (one-sided at the ends); prosthetic side = right: thigh_angle = hip_flexion_r, the knee
// encoder stands in as knee_flexion_r; load_fz = 0 N in right swing and, in each right stance of the
// events file, stance K of the recorded vertical GRF (--load-profile) stretched to its duration
// (700 N without a profile). Synthetic: the recording has no load cell.
//
// Adding a method: write an emitter (see emit_mlcm) and add it to kEmitters.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tandem/io/params.hpp"
#include "tandem/io/params_fsm.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_phase.hpp"
#include "tandem/io/params_supervisor.hpp"
#include "tandem/io/table.hpp"

namespace {

using tandem::io::DataError;

std::string flt(float v) {
  if (std::isnan(v)) return "std::numeric_limits<float>::quiet_NaN()";
  if (std::isinf(v)) return v > 0 ? "std::numeric_limits<float>::infinity()" : "-std::numeric_limits<float>::infinity()";
  char b[64];
  std::snprintf(b, sizeof b, "%af", static_cast<double>(v));
  return b;
}

/// Writes assignments `lhs = value;` into the body of a make function.
struct Emit {
  std::ostringstream body;
  void f(const std::string& lhs, float v) { body << "  " << lhs << " = " << flt(v) << ";\n"; }
  void i(const std::string& lhs, long v) { body << "  " << lhs << " = " << v << ";\n"; }
  void raw(const std::string& line) { body << "  " << line << "\n"; }
  // Fields derived by the params' configure(): written from the host's configure() result, used on
  // the target unless TANDEM_FW_CONFIGURE_ON_TARGET (then configure() runs there and derives them).
  void derived_begin() { body << "#if !TANDEM_FW_CONFIGURE_ON_TARGET\n"; }
  void derived_end() { body << "#endif\n"; }
  template <typename M>
  void mat(const std::string& lhs, const M& m) {
    body << "  " << lhs << ".resize(" << m.rows() << ", " << m.cols() << ");\n";
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < m.cols(); ++c) f(lhs + "(" + std::to_string(r) + ", " + std::to_string(c) + ")", m(r, c));
  }
  template <typename V>
  void vec(const std::string& lhs, const V& v) {
    body << "  " << lhs << ".resize(" << v.size() << ");\n";
    for (Eigen::Index k = 0; k < v.size(); ++k) f(lhs + "(" + std::to_string(k) + ")", v(k));
  }
  template <typename T>
  void arr(const std::string& lhs, const T* a, int n) {
    for (int k = 0; k < n; ++k) f(lhs + "[" + std::to_string(k) + "]", a[k]);
  }
};

/// What an emitter returns: the C++ types and the header to include. The emitter writes the
/// assignments of every field of `p` (configurable and derived) into its Emit.
struct EntryCode {
  std::string include;          ///< e.g. "tandem/core/controller.hpp"
  std::string params_type;      ///< e.g. "tandem::ClmeParams<float>"
  std::string controller_type;  ///< e.g. "tandem::ClmeController<float>"
  std::string name;             ///< "<method>/<preset name>"
  float transmission_ratio = 1;
  bool init_status = false;     ///< the controller has init_status() (MLCM: delay line set-up)
  long params_size = 0;         ///< sizeof(params_type) on the host; 0: not checked (Eigen members)
};

// One field: `lhs` = "p.<path>" with the value of the loaded params' <path>.
#define TANDEM_FW_F(e, path) (e).f("p." #path, L.params.path)
#define TANDEM_FW_I(e, path) (e).i("p." #path, static_cast<long>(L.params.path))
// A JointControllerParams at `lhs` (e.g. "p.joint"), field by field.
void emit_joint(Emit& e, const std::string& lhs, const tandem::JointControllerParams<float>& j) {
  e.f(lhs + ".kp", j.kp);
  e.f(lhs + ".kd", j.kd);
  e.f(lhs + ".torque_limit", j.torque_limit);
  e.f(lhs + ".transmission_ratio", j.transmission_ratio);
}
#define TANDEM_FW_JOINT(e, path) emit_joint((e), "p." #path, L.params.path)
// The load cell's heel-strike detector (gait_estimators.hpp) at `lhs` (MLCM's "p.heel", the phase
// estimator's "p.load.detector").
void emit_heel(Emit& e, const std::string& lhs, const tandem::HeelStrikeParams<float>& h) {
  e.f(lhs + ".on_delta", h.on_delta);
  e.f(lhs + ".off_delta", h.off_delta);
  e.f(lhs + ".release_time", h.release_time);
  e.f(lhs + ".min_interval", h.min_interval);
  e.raw(lhs + ".fz0_mode = tandem::Fz0Mode(" + std::to_string(static_cast<int>(h.fz0_mode)) + ");");
  e.f(lhs + ".fz0", h.fz0);
  e.f(lhs + ".calibration_time", h.calibration_time);
  e.f(lhs + ".calibration_max_spread", h.calibration_max_spread);
  e.f(lhs + ".calibration_max_abs", h.calibration_max_abs);
  e.f(lhs + ".fz_min", h.fz_min);
  e.f(lhs + ".fz_max", h.fz_max);
  e.f(lhs + ".stuck_time", h.stuck_time);
}
// A Fourier series of the phase estimator at `lhs`: its harmonics and every coefficient slot.
void emit_fourier(Emit& e, const std::string& lhs, const tandem::PhaseFourier<float>& f) {
  e.i(lhs + ".harmonics", f.harmonics);
  e.arr(lhs + ".coef", f.coef, tandem::kPhaseMaxCoefficients);
}

EntryCode emit_clme(const std::string& path, Emit& e) {
  const tandem::io::LoadedClme<float> L = tandem::io::load_clme<float>(path);
  const tandem::ClmeParams<float>& p = L.params;
  const tandem::ClmeMapping<float>& m = p.mapping;
  e.i("p.mapping.n_human", m.n_human);
  e.i("p.mapping.n_prosthetic", m.n_prosthetic);
  e.i("p.mapping.input_order", m.input_order);
  e.i("p.mapping.output_order", m.output_order);
  e.mat("p.mapping.K", m.K);
  e.vec("p.mapping.k", m.k);
  // (mean/std of the training data: informative only, not used online; not written)
  for (int j = 0; j < tandem::kMaxProstheticJoints; ++j) {
    const tandem::KalmanParams<float>& k = p.kalman[j];
    const std::string kj = "p.kalman[" + std::to_string(j) + "]";
    e.i(kj + ".order", k.order);
    e.f(kj + ".process_noise", k.process_noise);
    if (k.R.size() > 0) e.mat(kj + ".R", k.R);
    e.raw(kj + ".mode = tandem::KalmanGainMode(" + std::to_string(static_cast<int>(k.mode)) + ");");
    e.f(kj + ".nominal_dt", k.nominal_dt);
    e.f(kj + ".gate_chi2", k.gate_chi2);
    e.i(kj + ".max_consecutive_gated", k.max_consecutive_gated);
    e.i(kj + ".velocity_bias", k.velocity_bias ? 1 : 0);
    e.f(kj + ".bias_process_noise", k.bias_process_noise);
    e.f(kj + ".bias_initial_sd", k.bias_initial_sd);
    e.f(kj + ".velocity_prior_sd", k.velocity_prior_sd);
    e.f(kj + ".start_blend", k.start_blend);
    e.f(kj + ".angle_min", k.angle_min);
    e.f(kj + ".angle_max", k.angle_max);
    e.f(kj + ".velocity_abs_max", k.velocity_abs_max);
    // Derived on the host by ClmeParams::configure() (Riccati iteration in double), cast to float.
    e.derived_begin();
    if (k.P_inf.size() > 0) e.mat(kj + ".P_inf", k.P_inf);
    if (k.mode == tandem::KalmanGainMode::kSteadyState) {
      e.arr(kj + ".S_inf_diag", k.S_inf_diag, tandem::kMaxKalmanOrder);
      for (int g = 0; g < tandem::kKalmanGateMasks; ++g)
        for (int r = 0; r < tandem::kMaxKalmanState; ++r)
          e.arr(kj + ".K_gate[" + std::to_string(g) + "][" + std::to_string(r) + "]", k.K_gate[g][r],
                tandem::kMaxKalmanOrder);
    }
    e.derived_end();
  }
  e.arr("p.angle_min", p.angle_min, tandem::kMaxHumanJoints);
  e.arr("p.angle_max", p.angle_max, tandem::kMaxHumanJoints);
  TANDEM_FW_F(e, velocity_abs_max);
  TANDEM_FW_F(e, accel_abs_max);
  TANDEM_FW_F(e, max_dt);
  TANDEM_FW_F(e, velocity_hold_tau);
  TANDEM_FW_F(e, hold_time);
  e.arr("p.safe_angle", p.safe_angle, tandem::kMaxProstheticJoints);
  TANDEM_FW_F(e, safe_tau);
  TANDEM_FW_JOINT(e, joint);
  EntryCode c{"tandem/core/controller.hpp", "tandem::ClmeParams<float>", "tandem::ClmeController<float>",
              "clme/" + L.info.name, p.joint.transmission_ratio};
  return c;
}

EntryCode emit_mlcm(const std::string& path, Emit& e) {
  const tandem::io::LoadedMlcm<float> L = tandem::io::load_mlcm<float>(path);
  for (int k = 0; k < 3; ++k) {
    e.f("p.mapping.b0[" + std::to_string(k) + "]", L.params.mapping.b0[k]);
    e.f("p.mapping.b1[" + std::to_string(k) + "]", L.params.mapping.b1[k]);
  }
  TANDEM_FW_F(e, mapping.hip_min);
  TANDEM_FW_F(e, mapping.hip_max);
  TANDEM_FW_F(e, mapping.knee_min);
  TANDEM_FW_F(e, mapping.knee_max);
  TANDEM_FW_F(e, lag.a0);
  TANDEM_FW_F(e, lag.a1);
  TANDEM_FW_F(e, lag.a2);
  TANDEM_FW_F(e, lag.rate_max);
  TANDEM_FW_F(e, gait.period_min);
  TANDEM_FW_F(e, gait.period_max);
  TANDEM_FW_F(e, gait.period_fallback);
  TANDEM_FW_F(e, gait.hip_max_lo);
  TANDEM_FW_F(e, gait.hip_max_hi);
  TANDEM_FW_F(e, gait.hip_min_lo);
  TANDEM_FW_F(e, gait.hip_min_hi);
  TANDEM_FW_F(e, gait.speed_min);
  TANDEM_FW_F(e, gait.speed_max);
  TANDEM_FW_F(e, gait.leg_length);
  TANDEM_FW_F(e, gait.moving_range);
  emit_heel(e, "p.heel", L.params.heel);
  TANDEM_FW_F(e, control_rate);
  TANDEM_FW_F(e, rate_headroom);
  TANDEM_FW_F(e, hip_filter_window);
  TANDEM_FW_F(e, speed_rate_max);
  TANDEM_FW_F(e, hip_abs_min);
  TANDEM_FW_F(e, hip_abs_max);
  TANDEM_FW_F(e, hip_rate_max);
  TANDEM_FW_F(e, max_dt);
  TANDEM_FW_F(e, hold_time);
  TANDEM_FW_F(e, safe_angle);
  TANDEM_FW_F(e, safe_tau);
  TANDEM_FW_F(e, ref_min);
  TANDEM_FW_F(e, ref_max);
  TANDEM_FW_JOINT(e, stance);
  TANDEM_FW_JOINT(e, swing);
  TANDEM_FW_F(e, gain_blend_time);
  e.derived_begin();  // derived by MlcmParams::configure()
  TANDEM_FW_I(e, delay_capacity);
  TANDEM_FW_I(e, filter_window);
  TANDEM_FW_F(e, lag_min);
  TANDEM_FW_F(e, lag_max);
  e.derived_end();
  EntryCode c{"tandem/core/mlcm.hpp", "tandem::MlcmParams<float>", "tandem::MlcmController<float>",
              "mlcm/" + L.info.name, L.params.stance.transmission_ratio, true,
              static_cast<long>(sizeof(tandem::MlcmParams<float>))};
  return c;
}

EntryCode emit_fsm(const std::string& path, Emit& e) {
  const tandem::io::LoadedFsm<float> L = tandem::io::load_fsm<float>(path);
  for (int k = 0; k < tandem::kFsmPhaseCount; ++k) {
    const std::string ph = "p.phase[" + std::to_string(k) + "]";
    e.f(ph + ".stiffness", L.params.phase[k].stiffness);
    e.f(ph + ".damping", L.params.phase[k].damping);
    e.f(ph + ".equilibrium", L.params.phase[k].equilibrium);
  }
  TANDEM_FW_F(e, es_ls_load);
  TANDEM_FW_F(e, es_ls_velocity);
  TANDEM_FW_F(e, toe_off_load);
  TANDEM_FW_F(e, sf_se_angle);
  TANDEM_FW_F(e, sf_se_velocity);
  TANDEM_FW_F(e, heel_strike_load);
  TANDEM_FW_F(e, se_es_angle);
  e.arr("p.min_time", L.params.min_time, tandem::kFsmPhaseCount);
  TANDEM_FW_F(e, swing_timeout);
  TANDEM_FW_F(e, load_offset);
  TANDEM_FW_F(e, load_min);
  TANDEM_FW_F(e, load_max);
  TANDEM_FW_F(e, load_rate_max);
  TANDEM_FW_F(e, load_stuck_band);
  TANDEM_FW_F(e, load_stuck_time);
  TANDEM_FW_F(e, load_recover_time);
  TANDEM_FW_F(e, angle_min);
  TANDEM_FW_F(e, angle_max);
  TANDEM_FW_F(e, velocity_abs_max);
  TANDEM_FW_F(e, max_dt);
  TANDEM_FW_JOINT(e, joint);
  e.derived_begin();  // derived by FsmParams::configure()
  for (int k = 0; k < tandem::kFsmPhaseCount; ++k) {
    for (const char* which : {"phase_joint", "damping_joint"}) {
      const tandem::JointControllerParams<float>& j =
          std::string(which) == "phase_joint" ? L.params.phase_joint[k] : L.params.damping_joint[k];
      emit_joint(e, std::string("p.") + which + "[" + std::to_string(k) + "]", j);
    }
  }
  e.derived_end();
  EntryCode c{"tandem/core/controller.hpp", "tandem::FsmParams<float>", "tandem::FsmController<float>",
              "fsm/" + L.info.name, L.params.joint.transmission_ratio, false,
              static_cast<long>(sizeof(tandem::FsmParams<float>))};
  return c;
}

EntryCode emit_phase(const std::string& path, Emit& e) {
  const tandem::io::LoadedPhase<float> L = tandem::io::load_phase<float>(path);
  TANDEM_FW_F(e, portrait.thigh_center);
  TANDEM_FW_F(e, portrait.velocity_scale);
  TANDEM_FW_F(e, portrait.amplitude);
  TANDEM_FW_F(e, portrait.velocity_cutoff);
  TANDEM_FW_F(e, observer.period_prior);
  TANDEM_FW_F(e, observer.period_prior_sd);
  TANDEM_FW_F(e, observer.period_min);
  TANDEM_FW_F(e, observer.period_max);
  TANDEM_FW_F(e, observer.rate_noise);
  TANDEM_FW_F(e, observer.correlation_time);
  TANDEM_FW_F(e, observer.gate);
  TANDEM_FW_F(e, observer.output_rate_max);
  emit_fourier(e, "p.observer.offset", L.params.observer.offset);
  emit_fourier(e, "p.observer.variance", L.params.observer.variance);
  TANDEM_FW_F(e, observer.variance_floor);
  e.raw(std::string("p.load.use = ") + (L.params.load.use ? "true;" : "false;"));
  e.raw(std::string("p.load.use_toe_off = ") + (L.params.load.use_toe_off ? "true;" : "false;"));
  emit_heel(e, "p.load.detector", L.params.load.detector);
  TANDEM_FW_F(e, load.heel_strike_phase);
  TANDEM_FW_F(e, load.heel_strike_sd);
  TANDEM_FW_F(e, load.toe_off_phase);
  TANDEM_FW_F(e, load.toe_off_sd);
  TANDEM_FW_F(e, load.missing_cycles);
  for (int j = 0; j < tandem::kPhaseKneeTerms; ++j)
    emit_fourier(e, "p.knee.term[" + std::to_string(j) + "]", L.params.knee.term[j]);
  TANDEM_FW_F(e, knee.x_min);
  TANDEM_FW_F(e, knee.x_max);
  TANDEM_FW_F(e, knee.y_min);
  TANDEM_FW_F(e, knee.y_max);
  TANDEM_FW_F(e, control_rate);
  TANDEM_FW_F(e, walk_on);
  TANDEM_FW_F(e, walk_off);
  TANDEM_FW_F(e, walk_time_constant);
  TANDEM_FW_F(e, thigh_min);
  TANDEM_FW_F(e, thigh_max);
  TANDEM_FW_F(e, thigh_rate_max);
  TANDEM_FW_F(e, max_dt);
  TANDEM_FW_F(e, hold_time);
  TANDEM_FW_F(e, safe_angle);
  TANDEM_FW_F(e, blend_time);
  TANDEM_FW_F(e, ref_min);
  TANDEM_FW_F(e, ref_max);
  TANDEM_FW_F(e, ref_rate_max);
  TANDEM_FW_JOINT(e, joint);
  e.derived_begin();  // derived by PhaseParams::configure()
  TANDEM_FW_F(e, rate_min);
  TANDEM_FW_F(e, rate_max);
  TANDEM_FW_F(e, rate_prior);
  TANDEM_FW_F(e, rate_prior_var);
  TANDEM_FW_F(e, dt_nominal);
  TANDEM_FW_F(e, velocity_lowpass);
  TANDEM_FW_F(e, inv_velocity_scale);
  TANDEM_FW_F(e, inv_amplitude);
  TANDEM_FW_F(e, inv_blend_time);
  TANDEM_FW_F(e, gate_sq);
  TANDEM_FW_F(e, heel_strike_var);
  TANDEM_FW_F(e, toe_off_var);
  e.i("p.map_harmonics", L.params.map_harmonics);
  const auto table = [&e](const char* name, int h, int j, float v) {
    char lhs[48];
    std::snprintf(lhs, sizeof lhs, "p.%s[%d][%d]", name, h, j);
    e.f(lhs, v);
  };
  for (int h = 0; h <= tandem::kPhaseMaxHarmonics; ++h) {
    for (int j = 0; j < 2; ++j) {
      table("map_cos", h, j, L.params.map_cos[h][j]);
      table("map_sin", h, j, L.params.map_sin[h][j]);
    }
    for (int j = 0; j < 4; ++j) {
      table("knee_cos", h, j, L.params.knee_cos[h][j]);
      table("knee_sin", h, j, L.params.knee_sin[h][j]);
    }
  }
  e.derived_end();
  EntryCode c{"tandem/core/phase.hpp", "tandem::PhaseParams<float>", "tandem::PhaseController<float>",
              "phase/" + L.info.name, L.params.joint.transmission_ratio, false,
              static_cast<long>(sizeof(tandem::PhaseParams<float>))};
  return c;
}

/// The supervisor block: assignments to `sp` (SupervisorParams) and `fp` (FallbackParams).
void emit_supervisor(const std::string& path, Emit& e) {
  const tandem::io::LoadedSupervisor<float> L = tandem::io::load_supervisor<float>(path);
  const tandem::SupervisorParams<float>& s = L.params;
#define TANDEM_FW_S(x) e.f("sp." #x, s.x)
  TANDEM_FW_S(gear_ratio);
  TANDEM_FW_S(torque_constant);
  TANDEM_FW_S(current_continuous);
  TANDEM_FW_S(current_peak);
  TANDEM_FW_S(thermal_tau);
  TANDEM_FW_S(thermal_release);
  TANDEM_FW_S(angle_min);
  TANDEM_FW_S(angle_max);
  TANDEM_FW_S(soft_zone);
  TANDEM_FW_S(soft_stiffness);
  TANDEM_FW_S(soft_damping);
  TANDEM_FW_S(velocity_limit);
  TANDEM_FW_S(velocity_damping);
  TANDEM_FW_S(torque_limit);
  TANDEM_FW_S(torque_rate_limit);
  TANDEM_FW_S(angle_margin);
  TANDEM_FW_S(velocity_plausible);
  TANDEM_FW_S(accel_plausible);
  TANDEM_FW_S(angle_jump_tolerance);
  TANDEM_FW_S(velocity_jump_tolerance);
  TANDEM_FW_S(frozen_time);
  TANDEM_FW_S(frozen_velocity);
  // the loop's period is the stream's (as the runtime sets nominal_dt = 1 / rate), not the file's
  e.raw("sp.nominal_dt = kInputPeriod;");
  TANDEM_FW_S(stale_periods);
  TANDEM_FW_S(fault_latch_time);
  e.raw("sp.safe_state = tandem::SafeState(" + std::to_string(static_cast<int>(s.safe_state)) + ");");
  e.raw("sp.estop_action = tandem::EstopAction(" + std::to_string(static_cast<int>(s.estop_action)) + ");");
  TANDEM_FW_S(safe_damping);
  TANDEM_FW_S(hold_stiffness);
  TANDEM_FW_S(hold_damping);
  TANDEM_FW_S(safe_torque_limit);
  TANDEM_FW_S(soft_start_time);
  TANDEM_FW_S(fade_out_time);
#undef TANDEM_FW_S
  e.raw("fp.input_fault_mask = " + std::to_string(L.fallback.input_fault_mask) + "u;");
  e.f("fp.fallback_time", L.fallback.fallback_time);
  e.f("fp.transition_rate", L.fallback.transition_rate);
  e.raw(std::string("fp.hot_standby = ") + (L.fallback.hot_standby ? "true;" : "false;"));
}

// method -> emitter.
const std::map<std::string, std::function<EntryCode(const std::string&, Emit&)>> kEmitters = {
    {"clme", &emit_clme},
    {"mlcm", &emit_mlcm},
    {"fsm", &emit_fsm},
    {"phase", &emit_phase},
};

struct Record {
  double t;
  double ha[2], hv[2];
  double thigh, load, knee, knee_v;
};

std::vector<double> central_diff(const Eigen::VectorXd& x, const Eigen::VectorXd& t) {
  const Eigen::Index n = x.size();
  std::vector<double> v(static_cast<std::size_t>(n), 0.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index a = i > 0 ? i - 1 : i, b = i + 1 < n ? i + 1 : i;
    v[static_cast<std::size_t>(i)] = (x(b) - x(a)) / (t(b) - t(a));
  }
  return v;
}

// Stance intervals of one side from "time_s,side,event" rows ("Foot Strike" / "Foot Off").
std::vector<std::pair<double, bool>> read_events(const std::string& path, const std::string& side) {
  std::ifstream f(path);
  if (!f) throw DataError(path + ": cannot open");
  std::string line;
  std::getline(f, line);
  if (line.rfind("time_s,side,event", 0) != 0) throw DataError(path + ": line 1: expected header time_s,side,event");
  std::vector<std::pair<double, bool>> ev;  // (time, stance after it)
  int ln = 1;
  while (std::getline(f, line)) {
    ++ln;
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string t, s, what;
    std::getline(ss, t, ',');
    std::getline(ss, s, ',');
    std::getline(ss, what);
    if (!what.empty() && what.back() == '\r') what.pop_back();
    if (s != side) continue;
    if (what != "Foot Strike" && what != "Foot Off")
      throw DataError(path + ": line " + std::to_string(ln) + ": unknown event \"" + what + "\"");
    ev.emplace_back(std::stod(t), what == "Foot Strike");
  }
  return ev;
}

// One stance of a recorded vertical ground reaction force (tab-separated "Time<TAB>Fy1", 300 Hz,
// Fukuchi et al. 2018): the `which`-th contact (0-based) found with hysteresis (on above 150 N, off
// after 5 samples below 30 N; the swing is exactly 0 N there), from its first non-zero sample to the
// last one before the release. Returns the force samples (N).
std::vector<double> read_stance_profile(const std::string& path, int which) {
  std::ifstream f(path);
  if (!f) throw DataError(path + ": cannot open");
  std::string line;
  std::getline(f, line);
  if (line.rfind("Time\tFy1", 0) != 0) throw DataError(path + ": line 1: expected header Time<TAB>Fy1");
  std::vector<double> fy;
  int ln = 1;
  while (std::getline(f, line)) {
    ++ln;
    if (line.empty()) continue;
    const std::size_t tab = line.find('\t');
    if (tab == std::string::npos) throw DataError(path + ": line " + std::to_string(ln) + ": expected two columns");
    const double v = std::stod(line.substr(tab + 1));
    if (!std::isfinite(v)) throw DataError(path + ": line " + std::to_string(ln) + ": non-finite force");
    fy.push_back(v);
  }
  const std::size_t n = fy.size();
  int found = -1;
  bool contact = false;
  std::size_t start = 0;
  int below = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!contact) {
      if (fy[i] > 150.0) {
        contact = true;
        below = 0;
        start = i;
        while (start > 0 && fy[start - 1] > 0.0) --start;
      }
    } else {
      below = fy[i] < 30.0 ? below + 1 : 0;
      if (below >= 5) {
        contact = false;
        std::size_t end = i - 5;  // last sample before the release
        while (end > start && !(fy[end] > 0.0)) --end;
        if (start > 0 && ++found == which) {
          if (end < start + 1) throw DataError(path + ": stance " + std::to_string(which) + " has fewer than 2 samples");
          return std::vector<double>(fy.begin() + long(start), fy.begin() + long(end) + 1);
        }
      }
    }
  }
  throw DataError(path + ": fewer than " + std::to_string(which + 1) + " complete stances");
}

/// One controller of the table: its parameter file(s) ("ctrl.json" or "ctrl.json+supervisor.json").
struct TableEntry {
  std::string spec;
  EntryCode code;
  std::string body;        ///< assignments to p
  std::string sup_body;    ///< assignments to sp, fp (supervised entries)
  bool supervised = false;
};

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string out, input, events, root = ".", load_profile;
    long max_samples = 0;
    int load_stance = 4;
    std::vector<std::string> params;
    for (int a = 1; a < argc; ++a) {
      const std::string s = argv[a];
      auto next = [&]() -> std::string {
        if (a + 1 >= argc) throw std::runtime_error(s + ": expected a value");
        return argv[++a];
      };
      if (s == "--out") out = next();
      else if (s == "--input") input = next();
      else if (s == "--events") events = next();
      else if (s == "--root") root = next();
      else if (s == "--samples") max_samples = std::stol(next());
      else if (s == "--load-profile") load_profile = next();
      else if (s == "--load-stance") load_stance = std::stoi(next());
      else if (!s.empty() && s[0] == '-') throw std::runtime_error("unknown option " + s);
      else params.push_back(s);
    }
    if (out.empty() || input.empty())
      throw std::runtime_error(
          "usage: tandem_fwgen --out FILE --input CSV [--events CSV] [--load-profile GRF.txt [--load-stance K]] "
          "[--root DIR] [params.json[+supervisor.json] ...]");
    auto full = [&](const std::string& rel) { return rel.size() && rel[0] == '/' ? rel : root + "/" + rel; };

    // ---- recorded stream --------------------------------------------------------------------
    const tandem::io::Table tab = tandem::io::read_table(full(input));
    const double d2r = tandem::kPi<double> / 180.0;
    const Eigen::VectorXd t = tab.column("time_s");
    const Eigen::VectorXd hip = tab.column("hip_flexion_l_deg") * d2r, knee = tab.column("knee_flexion_l_deg") * d2r;
    const Eigen::VectorXd thigh = tab.column("hip_flexion_r_deg") * d2r, pknee = tab.column("knee_flexion_r_deg") * d2r;
    for (Eigen::Index i = 1; i < t.size(); ++i)
      if (!(t(i) > t(i - 1))) throw DataError(full(input) + ": time_s not increasing at row " + std::to_string(i + 2));
    const std::vector<double> hv = central_diff(hip, t), kv = central_diff(knee, t), pkv = central_diff(pknee, t);
    std::vector<std::pair<double, bool>> ev;
    if (!events.empty()) ev = read_events(full(events), "Right");
    const std::vector<double> profile = load_profile.empty() ? std::vector<double>{} : read_stance_profile(full(load_profile), load_stance);
    Eigen::Index n = t.size();
    if (max_samples > 0 && max_samples < n) n = max_samples;
    // Synthetic load cell of the prosthetic (right) side: 0 N in swing; in each right stance (Foot
    // Strike .. Foot Off of the events file) the recorded stance profile stretched to its duration
    // (linear interpolation), or 700 N without a profile. A stance cut by the start or the end of
    // the recording is stretched as if it had the median stance duration of the complete ones.
    std::vector<double> load(static_cast<std::size_t>(n), 0.0);
    {
      std::vector<std::pair<double, double>> st;  // [strike, off]
      std::vector<double> full_dur;
      double open = -1e300;
      bool in_stance = !ev.empty() && !ev.front().second;  // before the first event: the opposite of it
      for (const auto& [te, strike] : ev) {
        if (strike) {
          open = te;
          in_stance = true;
        } else if (in_stance) {
          st.emplace_back(open, te);
          if (open > -1e299) full_dur.push_back(te - open);
          in_stance = false;
        }
      }
      if (in_stance) st.emplace_back(open, 1e300);
      std::sort(full_dur.begin(), full_dur.end());
      const double med = full_dur.empty() ? 0.6 : full_dur[full_dur.size() / 2];
      for (auto& [a, b] : st) {
        if (a < -1e299) a = b - med;
        if (b > 1e299) b = a + med;
      }
      for (Eigen::Index i = 0; i < n; ++i) {
        const double ti = t(i);
        for (const auto& [a, b] : st) {
          if (!(ti + 1e-9 >= a && ti < b - 1e-9)) continue;
          if (profile.empty()) {
            load[std::size_t(i)] = 700.0;
          } else {
            const double x = (ti - a) / (b - a) * double(profile.size() - 1);
            const std::size_t k = std::min(profile.size() - 2, static_cast<std::size_t>(std::max(0.0, x)));
            const double fr = std::clamp(x - double(k), 0.0, 1.0);
            load[std::size_t(i)] = profile[k] + fr * (profile[k + 1] - profile[k]);
          }
        }
      }
    }

    std::ostringstream o;
    o << "// GENERATED by tandem_fwgen (firmware/host/fwgen.cpp). Do not edit.\n"
      << "// inputs: " << input << (events.empty() ? "" : " + " + events)
      << (load_profile.empty() ? "" : " + stance " + std::to_string(load_stance) + " of " + load_profile) << ", " << n
      << " samples\n";
    std::vector<TableEntry> entries;
    std::vector<std::string> includes;
    for (const std::string& spec : params) {
      TableEntry te;
      te.spec = spec;
      std::string ctrl = spec, sup;
      const std::size_t plus = spec.find('+');
      if (plus != std::string::npos) {
        ctrl = spec.substr(0, plus);
        sup = spec.substr(plus + 1);
        te.supervised = true;
      }
      const tandem::io::ParamInfo info = tandem::io::read_param_info(full(ctrl));
      const auto it = kEmitters.find(info.method);
      if (it == kEmitters.end())
        throw std::runtime_error(ctrl + ": method \"" + info.method + "\" has no firmware emitter (firmware/host/fwgen.cpp)");
      Emit e;
      te.code = it->second(full(ctrl), e);
      te.body = e.body.str();
      o << "// controller " << entries.size() << ": " << ctrl << " (file hash " << info.hash << ")";
      if (te.supervised) {
        Emit es;
        emit_supervisor(full(sup), es);
        te.sup_body = es.body.str();
        te.code.name += "+supervisor";
        o << " + " << sup << " (file hash " << tandem::io::file_hash(full(sup)) << ")";
        includes.push_back("tandem/core/supervised_controller.hpp");
      }
      o << "\n";
      includes.push_back(te.code.include);
      entries.push_back(te);
    }
    o << "#include <cstddef>\n#include <cstdint>\n#include <limits>\n#include <new>\n\n#include \"fw_table.hpp\"\n";
    std::sort(includes.begin(), includes.end());
    includes.erase(std::unique(includes.begin(), includes.end()), includes.end());
    for (const std::string& inc : includes) o << "#include \"" << inc << "\"\n";
    o << "\n// 1: every controller's params configure() runs on the target (validation and derived fields);\n"
      << "// 0 (default): the derived fields come from the host's configure() (written below).\n"
      << "#ifndef TANDEM_FW_CONFIGURE_ON_TARGET\n#define TANDEM_FW_CONFIGURE_ON_TARGET 0\n#endif\n";
    o << "\nnamespace tandem::fw {\n\nconst char* const kInputSource = \"" << input << "\";\n";
    o << "const std::size_t kInputCount = " << n << ";\n";
    {
      std::vector<double> d;
      for (Eigen::Index i = 1; i < n; ++i) d.push_back(t(i) - t(i - 1));
      std::sort(d.begin(), d.end());
      const double period = d.empty() ? 0.01 : d[d.size() / 2];
      o << "const float kInputPeriod = " << flt(static_cast<float>(period)) << ";  // s, median sample interval\n";
    }
    o << "// t, seq, {hip, knee}, {hip_vel, knee_vel}, thigh, load_fz, knee_angle, knee_velocity (SI)\n";
    o << "const InputRecord kInputs[] = {\n";
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto F = [](double x) { return flt(static_cast<float>(x)); };
      const std::size_t k = static_cast<std::size_t>(i);
      o << "    {" << F(t(i)) << ", " << i << "u, {" << F(hip(i)) << ", " << F(knee(i)) << "}, {" << F(hv[k]) << ", "
        << F(kv[k]) << "}, " << F(thigh(i)) << ", " << F(load[k]) << ", " << F(pknee(i)) << ", " << F(pkv[k])
        << "},\n";
    }
    o << "};\n\nnamespace {\n";
    for (std::size_t k = 0; k < entries.size(); ++k) {
      const TableEntry& te = entries[k];
      const EntryCode& c = te.code;
      const std::string ks = std::to_string(k);
      if (c.params_size > 0)
        o << "\nstatic_assert(sizeof(" << c.params_type << ") == " << c.params_size
          << ", \"the params struct changed: update its emitter in firmware/host/fwgen.cpp\");";
      o << "\nalignas(" << c.controller_type << ") unsigned char g_storage_" << ks << "[sizeof(" << c.controller_type
        << ")];\n";
      if (te.supervised)
        o << "alignas(tandem::SupervisedController<float>) unsigned char g_sup_storage_" << ks
          << "[sizeof(tandem::SupervisedController<float>)];\n";
      o << "Controller<float>* make_" << ks << "(Status& status) {\n"
        << "  " << c.controller_type << "* c;\n  {\n"
        << "  " << c.params_type << " p;  // on the stack: only the controller's own copy stays in RAM\n"
        << te.body << "#if TANDEM_FW_CONFIGURE_ON_TARGET\n  status = p.configure();\n  if (!status.ok()) return nullptr;\n#endif\n"
        << "  c = new (g_storage_" << ks << ") " << c.controller_type << "(p);\n  }\n";
      if (c.init_status) o << "  status = c->init_status();\n  if (!status.ok()) return nullptr;\n";
      if (te.supervised) {
        o << "  tandem::SupervisorParams<float> sp;\n  tandem::FallbackParams<float> fp;\n"
          << te.sup_body << "  auto* sc = new (g_sup_storage_" << ks << ") tandem::SupervisedController<float>();\n"
          << "  Controller<float>* const chain[1] = {c};\n"
          << "  status = sc->configure(sp, fp, chain, 1);\n  if (!status.ok()) return nullptr;\n  return sc;\n}\n"
          << "void start_" << ks << "(Controller<float>& c) { static_cast<tandem::SupervisedController<float>&>(c).enable(); }\n";
      } else {
        o << "  status = Status::success();\n  return c;\n}\n";
      }
    }
    o << "\n}  // namespace\n\nconst std::size_t kControllerCount = " << entries.size() << ";\n";
    o << "const ControllerEntry kControllers[] = {\n";
    for (std::size_t k = 0; k < entries.size(); ++k)
      o << "    {\"" << entries[k].code.name << "\", \"" << entries[k].spec << "\", &make_" << k << ", "
        << (entries[k].supervised ? "&start_" + std::to_string(k) : std::string("nullptr")) << ", "
        << flt(entries[k].code.transmission_ratio) << "},\n";
    o << "    {nullptr, nullptr, nullptr, nullptr, 1.0f},  // end of table\n};\n\n}  // namespace tandem::fw\n";

    const std::string tmp = out + ".tmp";
    {
      std::ofstream f(tmp);
      f << o.str();
      if (!f) throw std::runtime_error(tmp + ": cannot write");
    }
    if (std::rename(tmp.c_str(), out.c_str()) != 0) throw std::runtime_error(out + ": cannot write");
    return 0;
  } catch (const std::exception& ex) {
    std::cerr << "tandem_fwgen: " << ex.what() << "\n";
    return 1;
  }
}
