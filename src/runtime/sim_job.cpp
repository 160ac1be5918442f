#include "tandem/runtime/sim_job.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "tandem/eval/fault_summary.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/input_names.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/runtime/runner.hpp"
#include "tandem/sim/scenarios.hpp"

namespace tandem::runtime {

namespace {
constexpr double kR2D = 180.0 / kPi<double>;

io::RunRecord make_record(const SimJob& job, const runtime::ControllerStack& st, const sim::Scenario& sc,
                          const sim::SimTrace& r, const SimJobResult& res, const std::string& params_path,
                          const std::string& supervisor) {
  io::RunRecord rec;
  rec.kind = "sim";
  rec.controller = st.primary->name();
  rec.params_path = io::absolute_path(params_path);
  rec.files = sim_used_files(params_path, supervisor, sc.files);
  rec.params_name = st.info.name;
  rec.params_hash = st.info.hash;
  rec.input = sc.name;
  rec.command = job.command.empty() ? "tandem sim" : job.command;
  rec.notes.push_back("level 1: one prosthetic knee on a prescribed thigh (docs/simulation.md)");
  rec.notes.push_back(sim_stack_note(st.primary->name(), res.rate_hz, res.transmission_ratio, job.seed));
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
  throw io::OptionError("unknown controller '" + controller + "' (expected clme, mlcm, fsm or phase)");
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
                 {"faults_raised_names", eval::fault_mask_names(o.faults_raised)},
                 {"latched", o.latched},
                 {"recovered", o.recovered},
                 {"recovery_time_s", o.recovered ? nlohmann::json(o.recovery_time) : nlohmann::json(nullptr)}});
  j["faults"] = f;
  j["fault_summary"] = eval::fault_summary_json(metrics.faults);
  j["fault_bits"] = eval::fault_bit_table_json();
  return j;
}

namespace {
std::atomic<Level2Job> g_level2{nullptr};
}  // namespace

void set_level2_job(Level2Job job) { g_level2.store(job); }

bool level2_available() { return g_level2.load() != nullptr; }

std::string SimJob::resolve(const std::string& spec) const { return io::resolve_option_input(spec, data_root); }

std::string SimJob::bundled(const std::string& relative) const {
  return (std::filesystem::path(data_root) / relative).string();
}

std::string sim_stack_note(const std::string& controller, double rate_hz, double transmission_ratio, std::uint64_t seed) {
  return "controller " + controller + " behind its supervisor at " + std::to_string(rate_hz).substr(0, 6) +
         " Hz; actuator transmission " + std::to_string(transmission_ratio).substr(0, 4) + ":1; seed " +
         std::to_string(seed);
}

std::vector<io::UsedFile> sim_used_files(const std::string& params, const std::string& supervisor,
                                         const std::vector<std::string>& inputs) {
  std::vector<io::UsedFile> u{io::used_file("params", params)};
  if (!supervisor.empty()) u.push_back(io::used_file("supervisor", supervisor));
  for (const std::string& f : inputs) u.push_back(io::used_file("scenario", f));
  return u;
}

SimJobResult run_sim_job(const SimJob& job) {
  if (job.level != 1 && job.level != 2) throw io::OptionError("--level must be 1 or 2, got " + std::to_string(job.level));
  const Level2Job level2 = job.level == 2 ? g_level2.load() : nullptr;
  if (job.level == 2 && !level2)
    throw io::OptionError("--level 2 (MuJoCo planar walker) is not built into this tandem: MuJoCo was not found "
                     "at configure time (Debian: libmujoco-dev libqhull-dev libgl-dev)");
  if (job.out.empty()) throw io::OptionError("no output directory (--out DIR)");
  if (!(std::isfinite(job.body_mass) && job.body_mass >= 20 && job.body_mass <= 300))
    throw io::OptionError("--body-mass: expected a number in [20, 300] kg, got " + std::to_string(job.body_mass));
  if (job.rate_hz != 0 && !(std::isfinite(job.rate_hz) && job.rate_hz >= 10 && job.rate_hz <= 20000))
    throw io::OptionError("--rate: expected a number in [10, 20000] Hz, got " + std::to_string(job.rate_hz));

  std::string params = job.resolve(job.params);
  if (params.empty()) {
    if (job.controller.empty()) throw io::OptionError("give --controller or --params");
    params = job.resolve(default_params(job.controller));
  }
  const std::string supervisor = job.resolve(job.supervisor);
  const io::Overwrite ow = job.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  io::refuse_output_is_input("--out", job.out, {{"--params", params}, {"--supervisor", supervisor}});
  io::check_output_free(job.out, ow);  // before the work
  const io::ParamInfo info = io::read_param_info(params);
  if (!job.controller.empty() && job.controller != info.method)
    throw io::OptionError("--controller " + job.controller + " but " + params + " is a '" + info.method +
                     "' parameter file");
  const std::optional<io::Side> parsed_side = io::parse_side(job.prosthetic_side);
  if (!parsed_side)
    throw io::OptionError("--prosthetic-side: expected " + std::string(io::kSideSpellings) + ", got '" + job.prosthetic_side + "'");
  const io::Side side = *parsed_side;
  io::check_prosthetic_side(info, side, std::string("--prosthetic-side ") + io::to_string(side));
  std::vector<sim::FaultSpec> faults;
  for (const std::string& f : job.faults) {
    try {
      faults.push_back(sim::parse_fault(f));
    } catch (const std::invalid_argument& e) {
      throw io::OptionError(std::string("--fault: ") + e.what());
    }
  }
  // 0: the file's design rate; any other value is checked as given (and against the file's range)
  const double rate = job.rate_hz == 0 ? info.control_rate : job.rate_hz;
  io::check_control_rate(info, rate, "--rate");
  if (level2) return level2(job, ResolvedSimJob{params, supervisor, rate, side});

  sim::ScenarioOptions so;
  so.body_mass = job.body_mass;
  so.prosthetic_side = io::side_letter(side);
  const std::string ext = std::filesystem::path(job.scenario).extension().string();
  bool known_scenario = ext == ".csv" || ext == ".c3d" || ext == ".mot" || ext == ".sto";
  for (const auto& [k, d] : sim::scenario_names()) known_scenario = known_scenario || k == job.scenario;
  if (!known_scenario) {
    std::string known;
    for (const auto& [k, d] : sim::scenario_names()) known += (known.empty() ? "" : ", ") + k;
    throw io::OptionError("--scenario: unknown scenario '" + job.scenario + "' (expected one of: " + known + ")");
  }
  const sim::Scenario sc = sim::make_scenario(job.resolve(job.scenario), so, [&job](const std::string& p) { return job.bundled(p); });
  for (const sim::FaultSpec& f : faults)
    if (f.t0 > sc.t(sc.t.size() - 1))
      throw io::OptionError("--fault '" + f.text + "' starts after the scenario ends (" +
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

  // progress only for long runs (a short one finishes before a bar is of use)
  const bool show = job.progress && sc.t(sc.t.size() - 1) - sc.t(0) > 20.0;
  const auto progress_of = [&job, show](const std::string& label) -> std::function<void(double)> {
    if (!show) return nullptr;
    return [&job, label](double f) { job.progress(label, f); };
  };
  sim::RunOptions ro;
  sim::SimTrace baseline;
  if (!faults.empty()) {
    ro.progress = progress_of(res.controller + " baseline");
    baseline = sim::run_closed_loop(stack->supervised, &stack->supervised, sc, cfg, ro);
  }
  ro.faults = faults;
  ro.progress = progress_of(res.controller + (faults.empty() ? "" : " faulted") + " " + sc.name);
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

}  // namespace tandem::runtime
