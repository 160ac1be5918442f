#include "sim_job.hpp"

#include "fault_summary.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "command.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/runtime/runner.hpp"
#include "tandem/sim/scenarios.hpp"
#ifdef TANDEM_HAVE_MUJOCO
#include "tandem/sim/walker.hpp"
#endif

namespace tandem::app {

namespace {
constexpr double kR2D = 180.0 / kPi<double>;

struct Progress {
  bool on = false;
  std::string label;
  int last = -1;
  void operator()(double f) {
    if (!on) return;
    const int pct = static_cast<int>(f * 100.0);
    if (pct == last) return;
    last = pct;
    const int w = 30, fill = pct * w / 100;
    std::fprintf(stderr, "\r%-24s [%.*s%*s] %3d%%", label.c_str(), fill, "##############################", w - fill, "",
                 pct);
    if (pct >= 100) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }
};

// The run-record note on the controller stack, the same for both levels.
std::string stack_note(const std::string& controller, double rate_hz, double transmission_ratio, std::uint64_t seed) {
  return "controller " + controller + " behind its supervisor at " + std::to_string(rate_hz).substr(0, 6) +
         " Hz; actuator transmission " + std::to_string(transmission_ratio).substr(0, 4) + ":1; seed " +
         std::to_string(seed);
}

// Every file a simulation read, with its hash, for the run record.
std::vector<io::UsedFile> used_files(const std::string& params, const std::string& supervisor,
                                     const std::vector<std::string>& inputs) {
  std::vector<io::UsedFile> u{io::used_file("params", params)};
  if (!supervisor.empty()) u.push_back(io::used_file("supervisor", supervisor));
  for (const std::string& f : inputs) u.push_back(io::used_file("scenario", f));
  return u;
}

io::RunRecord make_record(const SimJob& job, const runtime::ControllerStack& st, const sim::Scenario& sc,
                          const sim::SimTrace& r, const SimJobResult& res, const std::string& params_path,
                          const std::string& supervisor) {
  io::RunRecord rec;
  rec.kind = "sim";
  rec.controller = st.primary->name();
  rec.params_path = io::absolute_path(params_path);
  rec.files = used_files(params_path, supervisor, sc.files);
  rec.params_name = st.info.name;
  rec.params_hash = st.info.hash;
  rec.input = sc.name;
  rec.command = invocation().empty() ? "tandem sim" : invocation();
  rec.notes.push_back("level 1: one prosthetic knee on a prescribed thigh (docs/simulation.md)");
  rec.notes.push_back(stack_note(st.primary->name(), res.rate_hz, res.transmission_ratio, job.seed));
  for (const std::string& n : sc.notes) rec.notes.push_back(n);
  for (std::size_t i = 0; i < res.outcomes.size(); ++i) rec.notes.push_back("fault " + std::to_string(i + 1) + ": " + res.outcomes[i].spec);
  rec.metrics = res.metrics.values;
  rec.prosthetic_side = io::side_of_letter(sc.prosthetic_side);
  rec.metrics["prosthetic_side_left"] = sc.prosthetic_side == 'L' ? 1 : 0;
  rec.metrics["rate_hz"] = res.rate_hz;
  for (std::size_t i = 0; i < res.outcomes.size(); ++i) {
    const sim::FaultOutcome& o = res.outcomes[i];
    const std::string p = "fault" + std::to_string(i + 1) + "_";
    rec.metrics[p + "max_abs_torque_nm"] = o.max_abs_torque;
    rec.metrics[p + "knee_min_deg"] = o.knee_min * kR2D;
    rec.metrics[p + "knee_max_deg"] = o.knee_max * kR2D;
    rec.metrics[p + "faults_raised"] = o.faults_raised;
    rec.metrics[p + "latched"] = o.latched ? 1 : 0;
    rec.metrics[p + "recovery_time_s"] = o.recovery_time;
  }
  for (const auto& e : sc.events) rec.events.push_back({e.t, e.side, e.heel_strike ? "heel_strike" : "toe_off"});
  rec.columns = {"t_s",        "knee_measured_deg", "knee_velocity_degps", "knee_recorded_deg", "ref_angle_deg",
                 "ref_velocity_degps", "torque_nm", "faults", "supervisor_mode", "fault_injected",
                 "thigh_deg",  "thigh_measured_deg", "load_n", "load_measured_n", "scenario_speed_kmh",
                 "speed_kmh",  "period_s", "lag_s", "phase", "heel_strike"};
  const Eigen::Index n = r.t.size();
  rec.series.resize(n, static_cast<Eigen::Index>(rec.columns.size()));
  const double nan = std::nan("");
  for (Eigen::Index k = 0; k < n; ++k) {
    const double row[] = {r.t(k),
                          r.theta(k) * kR2D,
                          r.dtheta(k) * kR2D,
                          r.knee_recorded.size() ? r.knee_recorded(k) * kR2D : nan,
                          r.ref_angle(k) * kR2D,
                          r.ref_velocity(k) * kR2D,
                          r.torque(k),
                          static_cast<double>(r.faults(k)),
                          static_cast<double>(r.mode(k)),
                          static_cast<double>(r.injected(k)),
                          r.thigh(k) * kR2D,
                          r.thigh_measured(k) * kR2D,
                          r.load(k),
                          r.load_measured(k),
                          r.speed.size() ? ms2kmh(r.speed(k)) : nan,
                          ms2kmh(r.est_speed(k)),
                          r.period(k),
                          r.lag(k),
                          static_cast<double>(r.phase(k)),
                          static_cast<double>(r.heel_strike(k))};
    for (Eigen::Index c = 0; c < rec.series.cols(); ++c) rec.series(k, c) = row[c];
  }
  return rec;
}
}  // namespace

std::string default_params(const std::string& controller) {
  if (controller == "clme") return "preset:clme/vallery2009_level";
  if (controller == "mlcm") return "preset:mlcm/lv2024_subject1";
  if (controller == "fsm") return "preset:fsm/default_knee";
  if (controller == "phase") return "preset:phase/schreiber2019";
  throw UsageError("unknown controller '" + controller + "' (expected clme, mlcm, fsm or phase)");
}

nlohmann::json SimJobResult::to_json() const {
  nlohmann::json j;
  j["run_dir"] = dir;
  j["controller"] = controller;
  j["params"] = params_name;
  j["scenario"] = scenario;
  j["rate_hz"] = rate_hz;
  j["transmission_ratio"] = transmission_ratio;
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [k, v] : metrics.values) m[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  j["metrics"] = m;
  nlohmann::json f = nlohmann::json::array();
  for (const auto& o : outcomes)
    f.push_back({{"spec", o.spec},
                 {"max_abs_torque_nm", o.max_abs_torque},
                 {"knee_min_deg", o.knee_min * kR2D},
                 {"knee_max_deg", o.knee_max * kR2D},
                 {"faults_raised", o.faults_raised},
                 {"faults_raised_names", fault_mask_names(o.faults_raised)},
                 {"latched", o.latched},
                 {"recovered", o.recovered},
                 {"recovery_time_s", o.recovered ? nlohmann::json(o.recovery_time) : nlohmann::json(nullptr)}});
  j["faults"] = f;
  j["fault_summary"] = fault_summary_json(metrics.faults);
  j["fault_bits"] = fault_bit_table_json();
  return j;
}

bool level2_available() {
#ifdef TANDEM_HAVE_MUJOCO
  return true;
#else
  return false;
#endif
}

#ifdef TANDEM_HAVE_MUJOCO
namespace {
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

// Level 2: the MuJoCo planar walker follows a recorded trial (both legs); the prosthetic knee is the
// controller stack's. Faults are injected by the level-1 runner only.
SimJobResult run_walker_job(const SimJob& job, const std::string& params, const std::string& supervisor, double rate) {
  if (!job.faults.empty())
    throw UsageError("--fault is supported at --level 1 only (the walker has no fault injector yet)");
  // The bundled trial is read from its C3D (the angle CSV beside it is the same trial without the
  // ankles): the feet then follow the recorded ankle motion (toe clearance, push-off).
  std::string trial_file;
  if (job.scenario == "recorded" || job.scenario == "steady")
    trial_file = bundled("data/btk_plugingait/PiG_Motion3_FF.c3d");
  else if (std::filesystem::path(job.scenario).extension() == ".csv" ||
           std::filesystem::path(job.scenario).extension() == ".c3d")
    trial_file = resolve_input(job.scenario);
  else
    throw UsageError("--level 2 follows a recorded trial of both legs: --scenario recorded (or steady, "
                                "the same), an angle CSV (ankles held neutral) or a Plug-in-Gait C3D, got '" +
                                job.scenario + "'");
  const double phys_dt = 0.001;
  const double every = 1.0 / (rate * phys_dt);
  if (std::abs(every - std::round(every)) > 1e-9 || every < 1)
    throw UsageError("--level 2: the control period must be a multiple of the 1 ms physics step, rate " +
                                std::to_string(rate) + " Hz");
  const io::Side side = prosthetic_side_of(job.prosthetic_side);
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

  SimJobResult res;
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
  res.metrics.faults = fault_counters_of(r.faults);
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
  rec.files = used_files(params, supervisor, {trial_file});
  rec.command = invocation().empty() ? "tandem sim --level 2" : invocation();
  rec.notes.push_back(std::string("level 2: MuJoCo planar walker following the recorded trial, prosthetic side ") +
                      io::to_string(side) + " (docs/simulation.md, Level 2); " +
                      (trial.prosthetic_ankle.size() > 0 ? "ankles follow the recorded ankle angles"
                                                         : "ankles held neutral (the trial has no ankle angles)"));
  rec.notes.push_back("pelvis support (PD on height and pitch) carries on average " +
                      std::to_string(100 * m.support_fz_body_weight).substr(0, 4) +
                      " % of body weight: the walker has no trunk balance");
  rec.notes.push_back(stack_note(res.controller, rate, res.transmission_ratio, job.seed));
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
}  // namespace
#endif

SimJobResult run_sim_job(const SimJob& job) {
  if (job.level != 1 && job.level != 2) throw UsageError("--level must be 1 or 2, got " + std::to_string(job.level));
  if (job.level == 2 && !level2_available())
    throw UsageError("--level 2 (MuJoCo planar walker) is not built into this tandem: MuJoCo was not found "
                     "at configure time (Debian: libmujoco-dev libqhull-dev libgl-dev)");
  if (job.out.empty()) throw UsageError("no output directory (--out DIR)");
  if (!(std::isfinite(job.body_mass) && job.body_mass >= 20 && job.body_mass <= 300))
    throw UsageError("--body-mass: expected a number in [20, 300] kg, got " + std::to_string(job.body_mass));
  if (job.rate_hz != 0 && !(std::isfinite(job.rate_hz) && job.rate_hz >= 10 && job.rate_hz <= 20000))
    throw UsageError("--rate: expected a number in [10, 20000] Hz, got " + std::to_string(job.rate_hz));

  std::string params = resolve_input(job.params);
  if (params.empty()) {
    if (job.controller.empty()) throw UsageError("give --controller or --params");
    params = resolve_input(default_params(job.controller));
  }
  const std::string supervisor = resolve_input(job.supervisor);
  const io::Overwrite ow = job.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  refuse_output_is_input("--out", job.out, {{"--params", params}, {"--supervisor", supervisor}});
  io::check_output_free(job.out, ow);  // before the work
  const io::ParamInfo info = io::read_param_info(params);
  if (!job.controller.empty() && job.controller != info.method)
    throw UsageError("--controller " + job.controller + " but " + params + " is a '" + info.method +
                     "' parameter file");
  const io::Side side = prosthetic_side_of(job.prosthetic_side);
  if (side == io::Side::kNone)
    throw UsageError("--prosthetic-side: expected " + std::string(io::kSideSpellings) + ", got '" + job.prosthetic_side + "'");
  io::check_prosthetic_side(info, side, "--prosthetic-side " + job.prosthetic_side);
  std::vector<sim::FaultSpec> faults;
  for (const std::string& f : job.faults) {
    try {
      faults.push_back(sim::parse_fault(f));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--fault: ") + e.what());
    }
  }
  // 0: the file's design rate; any other value is checked as given (and against the file's range)
  const double rate = job.rate_hz == 0 ? info.control_rate : job.rate_hz;
  io::check_control_rate(info, rate, "--rate");
#ifdef TANDEM_HAVE_MUJOCO
  if (job.level == 2) return run_walker_job(job, params, supervisor, rate);
#endif

  sim::ScenarioOptions so;
  so.body_mass = job.body_mass;
  so.prosthetic_side = io::side_letter(side);
  const std::string ext = std::filesystem::path(job.scenario).extension().string();
  bool known_scenario = ext == ".csv" || ext == ".c3d" || ext == ".mot" || ext == ".sto";
  for (const auto& [k, d] : sim::scenario_names()) known_scenario = known_scenario || k == job.scenario;
  if (!known_scenario) {
    std::string known;
    for (const auto& [k, d] : sim::scenario_names()) known += (known.empty() ? "" : ", ") + k;
    throw UsageError("--scenario: unknown scenario '" + job.scenario + "' (expected one of: " + known + ")");
  }
  const sim::Scenario sc = sim::make_scenario(resolve_input(job.scenario), so, [](const std::string& p) { return bundled(p); });
  for (const sim::FaultSpec& f : faults)
    if (f.t0 > sc.t(sc.t.size() - 1))
      throw UsageError("--fault '" + f.text + "' starts after the scenario ends (" +
                                  std::to_string(sc.t(sc.t.size() - 1)).substr(0, 6) + " s)");

  auto stack = runtime::make_controller_stack(params, rate, supervisor);
  sim::SimConfig cfg;
  cfg.actuator = sim::actuator_preset(stack->transmission_ratio);
  cfg.sensors.seed = job.seed;
  cfg.control_dt = 1.0 / rate;
  cfg.substeps = std::max(1, static_cast<int>(std::ceil(cfg.control_dt / 0.001 - 1e-9)));
  cfg.initial_knee = sc.knee_recorded.size() ? sc.knee_recorded(0) : 0.0;
  cfg.stops.min_angle = stack->supervisor_params.angle_min;
  cfg.stops.max_angle = stack->supervisor_params.angle_max;
  cfg.stops.stiffness = 5.0e4;  // N m/rad: a mechanical stop (~1.5 deg at 1300 N m)
  cfg.stops.damping = 300;

  SimJobResult res;
  res.controller = stack->primary->name();
  res.params_name = stack->info.name;
  res.scenario = sc.name;
  res.rate_hz = rate;
  res.transmission_ratio = stack->transmission_ratio;
  res.dir = job.out;

  Progress bar;
  bar.on = job.progress && isatty(STDERR_FILENO) && sc.t(sc.t.size() - 1) - sc.t(0) > 20.0;
  sim::RunOptions ro;
  sim::SimTrace baseline;
  if (!faults.empty()) {
    bar.label = res.controller + " baseline";
    ro.progress = [&bar](double f) { bar(f); };
    baseline = sim::run_closed_loop(stack->supervised, &stack->supervised, sc, cfg, ro);
    bar.last = -1;
  }
  bar.label = res.controller + (faults.empty() ? "" : " faulted") + " " + sc.name;
  ro.faults = faults;
  ro.progress = [&bar](double f) { bar(f); };
  const sim::SimTrace r = sim::run_closed_loop(stack->supervised, &stack->supervised, sc, cfg, ro);
  sim::SimLimits lim;
  lim.torque_limit = stack->supervisor_params.torque_limit;
  lim.angle_min = stack->supervisor_params.angle_min;
  lim.angle_max = stack->supervisor_params.angle_max;
  res.metrics = sim::sim_metrics(r, sc, lim);
  if (!faults.empty()) res.outcomes = sim::fault_outcomes(r, baseline, faults);
  io::write_run(job.out, make_record(job, *stack, sc, r, res, params, supervisor), ow);
  return res;
}

}  // namespace tandem::app
