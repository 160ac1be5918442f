// Level 2 of runtime::run_sim_job: the MuJoCo planar walker follows a recorded trial of both legs,
// the prosthetic knee driven by the controller stack (docs/simulation.md, "Level 2").
#include "tandem/sim/walker_job.hpp"

#include <cmath>
#include <filesystem>
#include <string>

#include "tandem/eval/fault_summary.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/runtime/runner.hpp"
#include "tandem/sim/walker.hpp"

namespace tandem::sim {

namespace {
constexpr double kR2D = 180.0 / kPi<double>;

// The stack as a device powering up: simulate_walker() resets its controller at the start of the run;
// the supervised chain is disabled by reset(), so this enables it again (soft start), with a cold
// supervisor (no last torque, no i^2 t), as sim::run_closed_loop does at level 1.
class PoweredOnStack final : public Controller<double> {
 public:
  explicit PoweredOnStack(SupervisedController<double>& s) : s_(s) {}
  const char* name() const override { return s_.name(); }
  void reset() override {
    s_.reset();
    static_cast<SupervisorVars<double>&>(s_.supervisor()) = SupervisorVars<double>{};
    s_.enable();
  }
  Command<double> step(const Sample<double>& in) override { return s_.step(in); }
  const FaultCounters& counters() const override { return s_.counters(); }

 private:
  SupervisedController<double>& s_;
};

}  // namespace

// Faults are injected by the level-1 runner only.
runtime::SimJobResult run_walker_job(const runtime::SimJob& job, const runtime::ResolvedSimJob& resolved) {
  const std::string& params = resolved.params;
  const std::string& supervisor = resolved.supervisor;
  const double rate = resolved.rate_hz;
  if (!job.faults.empty())
    throw io::OptionError("--fault is supported at --level 1 only (the walker has no fault injector yet)");
  // The bundled trial is read from its C3D (the angle CSV beside it is the same trial without the
  // ankles): the feet then follow the recorded ankle motion (toe clearance, push-off).
  std::string trial_file;
  if (job.scenario == "recorded" || job.scenario == "steady")
    trial_file = job.bundled("data/btk_plugingait/PiG_Motion3_FF.c3d");
  else if (std::filesystem::path(job.scenario).extension() == ".csv" ||
           std::filesystem::path(job.scenario).extension() == ".c3d")
    trial_file = job.resolve(job.scenario);
  else
    throw io::OptionError("--level 2 follows a recorded trial of both legs: --scenario recorded (or steady, "
                                "the same), an angle CSV (ankles held neutral) or a Plug-in-Gait C3D, got '" +
                                job.scenario + "'");
  const double phys_dt = 0.001;
  const double every = 1.0 / (rate * phys_dt);
  if (std::abs(every - std::round(every)) > 1e-9 || every < 1)
    throw io::OptionError("--level 2: the control period must be a multiple of the 1 ms physics step, rate " +
                                std::to_string(rate) + " Hz");
  const io::Side side = resolved.side;
  const std::string pro = side == io::Side::kLeft ? "l" : "r";
  const sim::WalkerTrial trial = std::filesystem::path(trial_file).extension() == ".c3d"
                                     ? sim::walker_trial_from_c3d(trial_file, pro)
                                     : sim::walker_trial_from_angles_csv(trial_file, pro);
  auto stack = runtime::make_controller_stack(params, rate, supervisor);
  sim::WalkerConfig cfg;
  cfg.actuator = sim::actuator_preset(stack->transmission_ratio);
  cfg.sensors.seed = job.seed;
  cfg.timestep = phys_dt;
  cfg.control_every = static_cast<int>(std::round(every));
  cfg.stops.min_angle = stack->supervisor_params.angle_min;
  cfg.stops.max_angle = stack->supervisor_params.angle_max;
  PoweredOnStack device(stack->supervised);
  const sim::WalkerResult r = sim::simulate_walker(device, trial, cfg);
  const sim::WalkerMetrics& m = r.metrics;

  runtime::SimJobResult res;
  res.controller = stack->primary->name();
  res.params_name = stack->info.name;
  res.scenario = std::filesystem::path(trial_file).filename().string();
  res.rate_hz = rate;
  res.transmission_ratio = stack->transmission_ratio;
  res.dir = job.out;
  auto& v = res.metrics.values;
  v["knee_rmse_deg"] = m.knee_vs_recorded.rmse * kR2D;
  v["knee_correlation"] = m.knee_vs_recorded.correlation;
  v["ref_rmse_deg"] = m.knee_vs_reference.rmse * kR2D;
  v["max_abs_torque_nm"] = m.max_abs_torque;
  v["max_abs_torque_command_nm"] = m.max_abs_torque_command;
  v["torque_limit_nm"] = stack->supervisor_params.torque_limit;
  v["knee_min_deg"] = m.min_knee * kR2D;
  v["knee_max_deg"] = m.max_knee * kR2D;
  v["stance_to_swing_sound"] = m.stance_swing[0].stance_to_swing;
  v["stance_to_swing_prosthetic"] = m.stance_swing[1].stance_to_swing;
  v["stance_percent_sound"] = m.stance_swing[0].stance_percent;
  v["stance_percent_prosthetic"] = m.stance_swing[1].stance_percent;
  v["min_toe_clearance_sound_m"] = m.min_toe_clearance[0];
  v["min_toe_clearance_prosthetic_m"] = m.min_toe_clearance[1];
  v["stride_length_sound_m"] = m.mean_stride_length[0];
  v["stride_length_prosthetic_m"] = m.mean_stride_length[1];
  v["support_fz_mean_n"] = m.support_fz_mean;
  v["support_fz_peak_n"] = m.support_fz_peak;
  v["support_fz_body_weight"] = m.support_fz_body_weight;
  v["support_my_mean_nm"] = m.support_my_mean;
  v["support_my_peak_nm"] = m.support_my_peak;
  v["min_pelvis_height_m"] = m.min_pelvis_height;
  v["mujoco_warnings"] = m.mujoco_warnings;
  if (!m.finite) {
    // walker_metrics stops at a non-finite state or command: no tracking or gait figure is meaningful
    for (const char* k : {"knee_rmse_deg", "knee_correlation", "ref_rmse_deg", "stance_to_swing_sound",
                          "stance_to_swing_prosthetic", "stance_percent_sound", "stance_percent_prosthetic",
                          "min_toe_clearance_sound_m", "min_toe_clearance_prosthetic_m", "stride_length_sound_m",
                          "stride_length_prosthetic_m"})
      v[k] = std::nan("");
  }
  res.metrics.finite = m.finite;
  res.metrics.faults = eval::fault_counters_of(r.faults);
  // the drive saturates at the actuator's limit; the supervisor's limit is the one the commands must keep
  res.metrics.torque_within_limit = m.max_abs_torque_command <= stack->supervisor_params.torque_limit + 1e-9;
  res.metrics.angle_within_limits = m.min_knee >= cfg.stops.min_angle - 0.06 && m.max_knee <= cfg.stops.max_angle + 0.06;
  v["finite"] = m.finite ? 1 : 0;

  io::RunRecord rec;
  rec.kind = "sim";
  rec.controller = res.controller;
  rec.params_path = io::absolute_path(params);
  rec.params_name = stack->info.name;
  rec.params_hash = stack->info.hash;
  rec.input = trial_file;
  rec.prosthetic_side = side;
  rec.files = runtime::sim_used_files(params, supervisor, {trial_file});
  rec.command = job.command.empty() ? "tandem sim --level 2" : job.command;
  rec.notes.push_back(std::string("level 2: MuJoCo planar walker following the recorded trial, prosthetic side ") +
                      io::to_string(side) + " (docs/simulation.md, Level 2); " +
                      (trial.prosthetic_ankle.size() > 0 ? "ankles follow the recorded ankle angles"
                                                         : "ankles held neutral (the trial has no ankle angles)"));
  rec.notes.push_back("pelvis support (PD on height and pitch) carries on average " +
                      std::to_string(100 * m.support_fz_body_weight).substr(0, 4) +
                      " % of body weight: the walker has no trunk balance");
  rec.notes.push_back(runtime::sim_stack_note(res.controller, rate, res.transmission_ratio, job.seed));
  rec.metrics = v;
  rec.metrics["prosthetic_side_left"] = side == io::Side::kLeft ? 1 : 0;
  rec.metrics["rate_hz"] = rate;
  for (const auto& e : r.events)
    rec.events.push_back({e.t, io::side_letter(e.side == 'P' ? side : io::other_side(side)), e.kind == eval::GaitEvent::kHeelStrike ? "heel_strike" : "toe_off"});
  rec.columns = {"t_s", "knee_measured_deg", "knee_velocity_degps", "knee_recorded_deg", "ref_angle_deg",
                 "ref_velocity_degps", "torque_nm", "torque_command_nm", "faults", "thigh_deg", "sound_hip_deg",
                 "sound_knee_deg", "load_n", "sound_load_n", "toe_height_prosthetic_m", "toe_height_sound_m",
                 "pelvis_z_m", "support_fz_n", "support_my_nm"};
  const Eigen::Index n = r.t.size();
  rec.series.resize(n, static_cast<Eigen::Index>(rec.columns.size()));
  for (Eigen::Index k = 0; k < n; ++k) {
    const double row[] = {r.t(k), r.knee(k) * kR2D, r.knee_velocity(k) * kR2D, r.knee_recorded(k) * kR2D,
                          r.ref_angle(k) * kR2D, r.ref_velocity(k) * kR2D, r.torque(k), r.torque_command(k),
                          static_cast<double>(r.faults(k)), r.prosthetic_hip(k) * kR2D, r.sound_hip(k) * kR2D,
                          r.sound_knee(k) * kR2D, r.contact_force[1](k), r.contact_force[0](k), r.toe_height[1](k),
                          r.toe_height[0](k), r.pelvis_z(k), r.support_fz(k), r.support_my(k)};
    for (Eigen::Index c = 0; c < rec.series.cols(); ++c) rec.series(k, c) = row[c];
  }
  io::write_run(job.out, rec, job.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse);
  return res;
}

void register_walker_job() { runtime::set_level2_job(&run_walker_job); }

}  // namespace tandem::sim
