// Level-2 walker (MuJoCo 2.2.2) real-time factor: one iteration = one whole closed-loop run of the
// bundled trial (PiG_Motion3_FF, 2.9 s of walking, 1 ms physics step) with the FSM controller at
// every step, including the model compilation. Counter `rtf` = simulated seconds per wall-clock
// second (goal: >= 100). BM_WalkerPhysicsStep: one mj_step of the walker without the loop around it.
// Run: ./build/bench/tandem_bench --benchmark_filter=Walker
#include <benchmark/benchmark.h>

#include <string>

#include "tandem/io/params.hpp"
#include "tandem/sim/walker.hpp"

namespace {

const std::string kTrial = std::string(TANDEM_SOURCE_DIR) + "/data/btk_plugingait/PiG_Motion3_FF_angles.csv";

void BM_WalkerClosedLoopRun(benchmark::State& state) {
  const tandem::sim::WalkerTrial tr = tandem::sim::walker_trial_from_angles_csv(kTrial, "r");
  auto ctl = tandem::io::load_controller<double>(std::string(TANDEM_SOURCE_DIR) + "/params/fsm/default_knee.json");
  tandem::sim::WalkerConfig cfg;
  cfg.control_every = static_cast<int>(state.range(0));
  double simulated = 0;
  for (auto _ : state) {
    const tandem::sim::WalkerResult r = tandem::sim::simulate_walker(*ctl, tr, cfg);
    benchmark::DoNotOptimize(r.knee.data());
    if (!r.metrics.finite) state.SkipWithError("walker run not finite");
    simulated += static_cast<double>(r.t.size()) * cfg.timestep;
  }
  state.counters["rtf"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["sim_s"] = benchmark::Counter(simulated, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_WalkerClosedLoopRun)->Arg(1)->Arg(10)->Unit(benchmark::kMillisecond);

void BM_WalkerPhysicsStep(benchmark::State& state) {
  tandem::sim::WalkerConfig cfg;
  tandem::sim::Walker w(cfg);
  double q[tandem::sim::kWalkerJoints] = {}, dq[tandem::sim::kWalkerJoints] = {};
  q[tandem::sim::kRootZ] = 1.0;
  w.set_state(q, dq);
  tandem::sim::WalkerTargets tg;
  tg.q[tandem::sim::kRootZ] = w.standing_height();
  q[tandem::sim::kRootZ] = tg.q[tandem::sim::kRootZ];
  w.set_state(q, dq);  // standing on both feet: contacts active
  for (auto _ : state) w.step(tg, 0.0);
  state.counters["rtf"] = benchmark::Counter(static_cast<double>(state.iterations()) * cfg.timestep,
                                             benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WalkerPhysicsStep);

}  // namespace
