#include "sim_job.hpp"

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

namespace tandem::app {

namespace {
constexpr double kR2D = 180.0 / kPi<double>;

double default_rate(const std::string& method, const std::string& params) {
  if (method == "mlcm") return io::load_mlcm<double>(params).params.control_rate;
  if (method == "clme") return 1.0 / io::load_clme<double>(params).params.kalman[0].nominal_dt;
  return 100.0;  // FSM: paper 2's 100 Hz hardware loop
}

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

io::RunRecord make_record(const SimJob& job, const runtime::ControllerStack& st, const sim::Scenario& sc,
                          const sim::SimTrace& r, const SimJobResult& res, const std::string& params_path) {
  io::RunRecord rec;
  rec.kind = "sim";
  rec.controller = st.primary->name();
  rec.params_path = params_path;
  rec.params_name = st.info.name;
  rec.params_hash = st.info.hash;
  rec.input = sc.name;
  rec.command = invocation().empty() ? "tandem sim" : invocation();
  rec.notes.push_back("level 1: one prosthetic knee on a prescribed thigh (docs/simulation.md)");
  rec.notes.push_back("controller " + std::string(st.primary->name()) + " behind its supervisor at " +
                      std::to_string(res.rate_hz).substr(0, 6) + " Hz; actuator transmission " +
                      std::to_string(res.transmission_ratio).substr(0, 4) + ":1; seed " + std::to_string(job.seed));
  for (const std::string& n : sc.notes) rec.notes.push_back(n);
  for (std::size_t i = 0; i < res.outcomes.size(); ++i) rec.notes.push_back("fault " + std::to_string(i + 1) + ": " + res.outcomes[i].spec);
  rec.metrics = res.metrics.values;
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
  if (controller == "clme") return "params/clme/vallery2009_level.json";
  if (controller == "mlcm") return "params/mlcm/lv2024_subject1.json";
  if (controller == "fsm") return "params/fsm/default_knee.json";
  throw std::invalid_argument("unknown controller '" + controller + "' (expected clme, mlcm or fsm)");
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
                 {"latched", o.latched},
                 {"recovered", o.recovered},
                 {"recovery_time_s", o.recovered ? nlohmann::json(o.recovery_time) : nlohmann::json(nullptr)}});
  j["faults"] = f;
  return j;
}

SimJobResult run_sim_job(const SimJob& job) {
  // ---- level: 1 is the knee plant; 2 (the MuJoCo walker) is wired in here at merge -------------
  if (job.level == 2) throw std::invalid_argument("--level 2 (MuJoCo planar walker) is not built into this tandem yet");
  if (job.level != 1) throw std::invalid_argument("--level must be 1 or 2, got " + std::to_string(job.level));
  if (job.out.empty()) throw std::invalid_argument("no output directory (--out DIR)");
  if (!(std::isfinite(job.body_mass) && job.body_mass > 0)) throw std::invalid_argument("--body-mass must be > 0 kg");

  std::string params = job.params;
  if (params.empty()) {
    if (job.controller.empty()) throw std::invalid_argument("give --controller or --params");
    params = resource_path(default_params(job.controller));
  }
  const io::ParamInfo info = io::read_param_info(params);
  if (!job.controller.empty() && job.controller != info.method)
    throw std::invalid_argument("--controller " + job.controller + " but " + params + " is a '" + info.method +
                                "' parameter file");
  std::vector<sim::FaultSpec> faults;
  for (const std::string& f : job.faults) faults.push_back(sim::parse_fault(f));
  const double rate = job.rate_hz > 0 ? job.rate_hz : default_rate(info.method, params);
  if (!(std::isfinite(rate) && rate >= 10 && rate <= 20000))
    throw std::invalid_argument("control rate must be in 10..20000 Hz, got " + std::to_string(rate));

  sim::ScenarioOptions so;
  so.body_mass = job.body_mass;
  const sim::Scenario sc = sim::make_scenario(job.scenario, so, [](const std::string& p) { return resource_path(p); });
  for (const sim::FaultSpec& f : faults)
    if (f.t0 > sc.t(sc.t.size() - 1))
      throw std::invalid_argument("fault '" + f.text + "' starts after the scenario ends (" +
                                  std::to_string(sc.t(sc.t.size() - 1)).substr(0, 6) + " s)");

  auto stack = runtime::make_controller_stack(params, rate, job.supervisor);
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
  io::write_run(job.out, make_record(job, *stack, sc, r, res, params));
  return res;
}

}  // namespace tandem::app
