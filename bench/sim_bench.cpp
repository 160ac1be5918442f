// Level-1 simulation speed (goal: >= 1,000,000 plant steps per second per core, i.e. 1000x real time
// at 1 kHz). items_processed = plant RK4 steps.
//   PlantStep:        one RK4 step of the knee plant (prescribed thigh, stance load moment)
//   ClosedLoop/<ctl>: run_closed_loop on the steady scenario (~13.8 s of walking): scenario
//                     resampling, sensor models, the controller behind its supervisor, the plant
// Run: ./build/bench/tandem_bench --benchmark_filter=Sim
#include <benchmark/benchmark.h>

#include <cmath>

#include "tandem/runtime/runner.hpp"
#include "tandem/sim/scenarios.hpp"
#include "tandem/sim/sim_run.hpp"

namespace {

using namespace tandem::sim;

void BM_SimPlantStep(benchmark::State& state) {
  const ShankParams s;
  const ActuatorParams a = actuator_preset(50);
  EndStopParams e;
  e.stiffness = 5e4;
  e.damping = 300;
  constexpr int kN = 1000;
  static ThighMotion m[kN];
  for (int i = 0; i < kN; ++i) {
    const double t = i * 0.001, w = 2 * 3.14159265358979 / 1.07;
    m[i].phi = 0.35 * std::sin(w * t);
    m[i].dphi = 0.35 * w * std::cos(w * t);
    m[i].ddphi = -0.35 * w * w * std::sin(w * t);
    m[i].knee_moment = i < 600 ? 40 * std::sin(3.14159265358979 * i / 600.0) : 0.0;
  }
  PlantState x;
  x.theta = 0.3;
  int i = 0;
  for (auto _ : state) {
    rk4_step(s, a, e, m[i], 10.0 * std::sin(x.theta), 0.001, x);
    if (++i == kN) i = 0;
    benchmark::DoNotOptimize(x);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SimPlantStep);

void BM_SimClosedLoop(benchmark::State& state, const char* params, double rate) {
  const std::string src = TANDEM_SOURCE_DIR;
  const GaitCycle c = mean_cycle_from_csv(src + "/data/btk_plugingait/PiG_Motion3_FF_angles.csv",
                                          src + "/data/btk_plugingait/PiG_Motion3_FF_events.csv", 'R');
  const Scenario sc = scenario_steady(c, 10, ScenarioOptions{});
  auto stack = tandem::runtime::make_controller_stack(src + "/" + params, rate);
  SimConfig cfg;
  cfg.actuator = actuator_preset(stack->transmission_ratio);
  cfg.control_dt = 1.0 / rate;
  cfg.substeps = static_cast<int>(std::lround(cfg.control_dt / 0.001));
  cfg.stops.stiffness = 5e4;
  cfg.stops.damping = 300;
  std::int64_t plant_steps = 0;
  for (auto _ : state) {
    const SimTrace r = run_closed_loop(stack->supervised, &stack->supervised, sc, cfg);
    plant_steps += r.t.size() * cfg.substeps;
    benchmark::DoNotOptimize(r.theta.data());
  }
  state.SetItemsProcessed(plant_steps);
  state.counters["control_steps_per_run"] = static_cast<double>(plant_steps / cfg.substeps) /
                                            static_cast<double>(state.iterations());
}
BENCHMARK_CAPTURE(BM_SimClosedLoop, clme_1kHz, "params/clme/vallery2009_level.json", 1000.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimClosedLoop, fsm_100Hz, "params/fsm/default_knee.json", 100.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimClosedLoop, mlcm_100Hz, "params/mlcm/lv2024_subject1.json", 100.0)->Unit(benchmark::kMillisecond);

}  // namespace
