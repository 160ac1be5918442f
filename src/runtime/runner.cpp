#include "tandem/runtime/runner.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "tandem/io/params_fsm.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_phase.hpp"
#include "tandem/io/params_supervisor.hpp"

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
  if (!(std::isfinite(rate_hz) && rate_hz > 0))
    throw std::invalid_argument("rate must be a finite value > 0 Hz, got " + std::to_string(rate_hz));
  auto st = std::make_unique<ControllerStack>();
  st->info = io::read_param_info(params_path);
  st->primary = io::load_controller<double>(params_path);
  if (st->info.method == "clme") st->transmission_ratio = io::load_clme<double>(params_path).params.joint.transmission_ratio;
  if (st->info.method == "mlcm") st->transmission_ratio = io::load_mlcm<double>(params_path).params.stance.transmission_ratio;
  if (st->info.method == "fsm") st->transmission_ratio = io::load_fsm<double>(params_path).params.joint.transmission_ratio;
  if (st->info.method == "phase") st->transmission_ratio = io::load_phase<double>(params_path).params.joint.transmission_ratio;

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
      sup.params.gear_ratio = st->transmission_ratio;
    }
  }
  if (!sup_from.empty() && sup.params.gear_ratio != st->transmission_ratio)
    throw io::ParamError(sup_from + ": field supervisor.gear_ratio: expected the controller's transmission ratio " +
                         std::to_string(st->transmission_ratio) + " (" + params_path + "), got " +
                         std::to_string(sup.params.gear_ratio));
  sup.params.nominal_dt = 1.0 / rate_hz;
  if (sup.params.max_dt < 2.0 / rate_hz) sup.params.max_dt = 2.0 / rate_hz;
  st->supervisor_params = sup.params;
  Controller<double>* chain[1] = {st->primary.get()};
  const Status s = st->supervised.configure(sup.params, sup.fallback, chain, 1);
  if (!s.ok()) throw io::ParamError(params_path + ": supervisor: " + s.error);
  return st;
}

RunSummary run(const RunConfig& cfg) {
  std::unique_ptr<Backend> backend;
  double rate = cfg.rate_hz, duration = cfg.duration_s;
  ReplayBackend* replay = nullptr;
  if (cfg.backend == "replay") {
    if (cfg.input_log.empty()) throw std::invalid_argument("replay backend: no input log given");
    auto rb = std::make_unique<ReplayBackend>(cfg.input_log);
    if (rate <= 0) rate = rb->log().header.rate_hz;
    if (duration < 0) duration = static_cast<double>(rb->samples()) / rate;
    replay = rb.get();
    backend = std::move(rb);
  } else if (cfg.backend == "sim") {
    if (!(std::isfinite(rate) && rate > 0)) throw std::invalid_argument("rate must be > 0 Hz");
  } else {
    throw std::invalid_argument("unknown backend '" + cfg.backend + "' (expected sim or replay)");
  }
  std::unique_ptr<ControllerStack> stack = make_controller_stack(cfg.params, rate, cfg.supervisor);
  if (!backend) {
    SimBackendConfig sc;
    sc.trial_csv = cfg.trial_csv;
    sc.control_dt = 1.0 / rate;
    sc.actuator.transmission_ratio = stack->transmission_ratio;
    backend = std::make_unique<SimBackend>(sc);
  }

  LoopConfig lc;
  lc.rate_hz = rate;
  lc.duration_s = duration;
  lc.virtual_clock = cfg.virtual_clock;
  lc.realtime = cfg.realtime;
  lc.rt = cfg.rt;
  Loop loop(lc);

  std::unique_ptr<LogWriter> writer;
  if (!cfg.log_path.empty())
    writer = std::make_unique<LogWriter>(
        cfg.log_path, make_header(rate, cfg.virtual_clock, stack->primary->name(), backend->name(), stack->info.hash,
                                  cfg.params),
        cfg.log_queue);

  RunSummary sum;
  SupervisedController<double>& ctl = stack->supervised;
  ctl.enable();
  Backend& be = *backend;
  LogWriter* w = writer.get();
  std::uint32_t seq = 0;
  double max_abs = 0;
  std::uint64_t steps = 0, events = 0;
  const std::atomic<bool>* stop = cfg.stop;
  loop.add_task("control", 1, [&](const Tick& tk) {
    if (stop && stop->load(std::memory_order_relaxed)) return false;
    if (!be.begin_tick(tk.t)) return false;
    const Sample<double> in = be.read_sample(tk.t, seq++);
    const Command<double> c = ctl.step(in);
    be.actuator().command(c.torque);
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
    return true;
  });
  const int divider = std::max(1, static_cast<int>(std::lround(rate / std::max(cfg.slow_rate_hz, 1e-9))));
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
  if (replay) {
    sum.replay_samples = replay->samples();
    sum.replay_mismatches = replay->mismatches();
    sum.replay_first_mismatch = replay->first_mismatch();
  }
  return sum;
}

}  // namespace tandem::runtime
