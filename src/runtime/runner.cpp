#include "tandem/runtime/runner.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "tandem/core/mlcm.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/params_fsm.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_phase.hpp"
#include "tandem/io/params_supervisor.hpp"
#include "tandem/runtime/control_tick.hpp"

namespace tandem::runtime {

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw io::ParamError(path + ": cannot open");
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

std::unique_ptr<ControllerStack> make_controller_stack(const std::string& params_path, double rate_hz,
                                                       const std::string& supervisor_path) {
  auto st = std::make_unique<ControllerStack>();
  st->info = io::read_param_info(params_path);
  io::check_control_rate(st->info, rate_hz);
  st->primary = io::load_controller<double>(params_path);
  // the controller's transmission and its own torque limit (the largest it may command)
  double controller_limit = 0;
  if (st->info.method == "clme") {
    const JointControllerParams<double> j = io::load_clme<double>(params_path).params.joint;
    st->transmission_ratio = j.transmission_ratio;
    controller_limit = j.torque_limit;
  }
  if (st->info.method == "mlcm") {
    const MlcmParams<double> m = io::load_mlcm<double>(params_path).params;
    st->transmission_ratio = m.stance.transmission_ratio;
    controller_limit = std::max(m.stance.torque_limit, m.swing.torque_limit);
  }
  if (st->info.method == "fsm") {
    const JointControllerParams<double> j = io::load_fsm<double>(params_path).params.joint;
    st->transmission_ratio = j.transmission_ratio;
    controller_limit = j.torque_limit;
  }
  if (st->info.method == "phase") {
    const JointControllerParams<double> j = io::load_phase<double>(params_path).params.joint;
    st->transmission_ratio = j.transmission_ratio;
    controller_limit = j.torque_limit;
  }

  io::LoadedSupervisor<double> sup;
  std::string sup_from;
  if (!supervisor_path.empty()) {
    sup = io::load_supervisor<double>(supervisor_path);
    sup_from = supervisor_path;
  } else {
    const std::string text = slurp(params_path);
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_object() && j.contains("supervisor")) {
      sup = io::parse_supervisor<double>(text, params_path);
      sup_from = params_path;
    } else {
      // No supervisor given: the defaults, on the controller's transmission and never above the
      // torque limit its own file states.
      sup.params.gear_ratio = st->transmission_ratio;
      if (controller_limit > 0 && controller_limit < sup.params.torque_limit) {
        sup.params.torque_limit = controller_limit;
        sup.params.safe_torque_limit = std::min(sup.params.safe_torque_limit, controller_limit);
      }
    }
  }
  if (!sup_from.empty() && sup.params.gear_ratio != st->transmission_ratio)
    throw io::ParamError(sup_from + ": field supervisor.gear_ratio: expected the controller's transmission ratio " +
                         std::to_string(st->transmission_ratio) + " (" + params_path + "), got " +
                         std::to_string(sup.params.gear_ratio));
  sup.params.nominal_dt = 1.0 / rate_hz;  // the loop's period: every step's bound, and the stale threshold's unit
  st->supervisor_params = sup.params;
  Controller<double>* chain[1] = {st->primary.get()};
  const Status s = st->supervised.configure(sup.params, sup.fallback, chain, 1);
  if (!s.ok()) throw io::ParamError(params_path + ": supervisor: " + s.error);
  return st;
}

RunSummary run(const RunConfig& cfg) {
  std::unique_ptr<Backend> backend;
  double rate = cfg.rate_hz, duration = cfg.duration_s;
  // 0: the default rate (replay: the log's; sim: the parameter file's); anything else is checked
  std::string rate_from = "rate";
  ReplayBackend* replay = nullptr;
  if (cfg.backend != "replay" && cfg.backend != "sim" && cfg.backend != "can")
    throw std::invalid_argument("unknown backend '" + cfg.backend + "' (expected sim, replay or can)");
  if (cfg.backend == "replay") {
    if (cfg.input_log.empty()) throw std::invalid_argument("replay backend: no input log given");
    auto rb = std::make_unique<ReplayBackend>(cfg.input_log);
    if (rate == 0) {
      rate = rb->log().header.rate_hz;
      rate_from = cfg.input_log + ": header rate";
    }
    const io::Side logged = log_prosthetic_side(rb->log().header);
    if (logged != io::Side::kNone && cfg.prosthetic_side != io::Side::kNone && logged != cfg.prosthetic_side)
      throw io::DataError(cfg.input_log + ": the log was recorded for the " + io::to_string(logged) +
                          " prosthetic side, not the " + io::to_string(cfg.prosthetic_side) + " one (prosthetic side " +
                          io::to_string(cfg.prosthetic_side) + ")");
    replay = rb.get();
    backend = std::move(rb);
  } else if (rate == 0) {
    rate = io::read_param_info(cfg.params).control_rate;
  }
  std::unique_ptr<ControllerStack> stack;
  {
    const io::ParamInfo info = io::read_param_info(cfg.params);
    io::check_control_rate(info, rate, rate_from);  // before anything else uses the rate
    io::check_prosthetic_side(info, cfg.prosthetic_side,
                              std::string("prosthetic side ") + io::to_string(cfg.prosthetic_side));
    stack = make_controller_stack(cfg.params, rate, cfg.supervisor);
  }
  // the slow task runs every round(rate / slow rate) ticks (at most at the control rate)
  if (!(std::isfinite(cfg.slow_rate_hz) && cfg.slow_rate_hz >= 0.1 && cfg.slow_rate_hz <= kControlRateMaxHz))
    throw std::invalid_argument("slow rate: expected a finite rate in 0.1.." + std::to_string(int(kControlRateMaxHz)) +
                                " Hz, got " + std::to_string(cfg.slow_rate_hz));
  if (replay && duration < 0) duration = static_cast<double>(replay->samples()) / rate;
  RunSummary sum;
  CanBackend* can = nullptr;
  if (cfg.backend == "can") {
    CanBackendConfig cc = cfg.can;
    cc.rate_hz = rate;
    cc.transmission_ratio = stack->transmission_ratio;
    cc.trial_csv = cfg.trial_csv;
    cc.prosthetic_side = cfg.prosthetic_side;
    sum.warnings = check_can_config(cc, stack->supervisor_params);
    auto cb = std::make_unique<CanBackend>(cc);
    can = cb.get();
    backend = std::move(cb);
  }
  if (!backend) {
    SimBackendConfig sc;
    sc.trial_csv = cfg.trial_csv;
    sc.prosthetic_side = cfg.prosthetic_side;
    sc.control_dt = 1.0 / rate;
    sc.actuator.transmission_ratio = stack->transmission_ratio;
    auto sb = std::make_unique<SimBackend>(sc);
    for (const std::string& w : sb->warnings()) sum.warnings.push_back(w);
    backend = std::move(sb);
  }

  // a real motor fades out through the supervisor at the end (the duration or a stop request)
  const bool fade = backend->wants_fade_out();
  const SupervisorParams<double>& sp = stack->supervisor_params;
  const double fade_allow = fade ? sp.fade_out_time + sp.torque_limit / sp.torque_rate_limit + 10.0 / rate : 0.0;
  LoopConfig lc;
  lc.rate_hz = rate;
  lc.duration_s = duration + fade_allow;
  lc.virtual_clock = cfg.virtual_clock;
  lc.realtime = cfg.realtime;
  lc.rt = cfg.rt;
  Loop loop(lc);

  std::unique_ptr<LogWriter> writer;
  if (!cfg.log_path.empty())
    io::refuse_same_file(cfg.log_path, {{"replay log", cfg.input_log},
                                        {"parameter file", cfg.params},
                                        {"supervisor file", cfg.supervisor},
                                        {"trial", cfg.trial_csv}});
  if (!cfg.log_path.empty())
    writer = std::make_unique<LogWriter>(
        cfg.log_path, make_header(rate, cfg.virtual_clock, stack->primary->name(), backend->name(), stack->info.hash,
                                  cfg.params, cfg.prosthetic_side),
        cfg.log_queue, cfg.replace_log);

  SupervisedController<double>& ctl = stack->supervised;
  ctl.enable();
  Backend& be = *backend;
  LogWriter* w = writer.get();
  std::uint32_t seq = 0;
  double max_abs = 0;
  std::uint64_t steps = 0, events = 0;
  const std::atomic<bool>* stop = cfg.stop;
  ControlTicker ticker(be, ctl);
  const auto end_tick = static_cast<std::uint64_t>(std::llround(duration * rate));
  bool fading = false;
  double fade_start = 0;
  loop.add_task("control", 1, [&](const Tick& tk) {
    const bool stop_req = (stop && stop->load(std::memory_order_relaxed)) || (fade && tk.index >= end_tick);
    if (stop_req && !fade) return false;
    if (stop_req && !fading) {
      fading = true;
      fade_start = tk.t;
      ctl.disable();
    }
    if (!ticker.tick(tk.t, seq++)) return false;
    const Sample<double>& in = ticker.sample();
    const Command<double>& c = ticker.command();
    ++steps;
    if (std::fabs(c.torque) > max_abs) max_abs = std::fabs(c.torque);
    if (w) {
      LogRecord r;
      r.kind = static_cast<std::uint32_t>(RecordKind::kTick);
      r.tick = tk.index;
      fill_sample(r, in);
      fill_command(r, c);
      r.latency_ns = tk.latency_ns;
      r.finish_ns = tk.prev_finish_ns;
      r.supervisor_mode = static_cast<std::uint32_t>(ctl.supervisor().mode);
      r.active = static_cast<std::uint32_t>(ctl.active());
      w->push(r);
    }
    if (fading) {
      // done once the torque is zero with the supervisor disabled, or in a latched state (its safe
      // state, or the estop, is what the motor gets until shutdown), or when the allowance is over
      const SupervisorMode m = ctl.supervisor().mode;
      if ((m == SupervisorMode::kDisabled && c.torque == 0.0) || m == SupervisorMode::kFaulted ||
          m == SupervisorMode::kEstop || tk.t - fade_start >= fade_allow)
        return false;
    }
    return true;
  });
  const int divider = std::max(1, static_cast<int>(std::lround(rate / cfg.slow_rate_hz)));
  loop.add_task("fault_log", divider, [&](const Tick& tk) {
    FaultLogEntry<double> e;
    while (ctl.supervisor().log.pop(e)) {
      ++events;
      if (!w) continue;
      LogRecord r;
      r.kind = static_cast<std::uint32_t>(RecordKind::kFault);
      r.tick = tk.index;
      r.seq = e.seq;
      r.t = e.t;
      r.faults = e.cause;
      r.phase = static_cast<std::int32_t>(e.kind);
      r.torque = e.value;
      w->push(r);
    }
    return true;
  });
  sum.loop = loop.run();
  be.shutdown();
  if (writer) {
    writer->close();
    sum.log_records = writer->written();
    sum.log_dropped = writer->dropped();
  }
  sum.controller = stack->primary->name();
  sum.backend = be.name();
  sum.params_hash = stack->info.hash;
  sum.rate_hz = rate;
  sum.ticks = steps;
  sum.fault_events = events;
  sum.counters = ctl.counters();
  sum.max_abs_torque = max_abs;
  sum.final_mode = ctl.supervisor().mode;
  sum.device_fault_ticks = ticker.device_fault_ticks();
  if (can) sum.can = can->stats();
  if (replay) {
    sum.replay_samples = replay->samples();
    sum.replay_mismatches = replay->mismatches();
    sum.replay_first_mismatch = replay->first_mismatch();
  }
  return sum;
}

}  // namespace tandem::runtime
