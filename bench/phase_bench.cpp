// One step of the phase estimator (thigh velocity filter, portrait angle, offset and variance maps,
// Kalman phase observer with the load cell's heel strikes and toe offs, output phase, 3-term knee
// model with its velocity, blend, slew limit, PD) per iteration, float and double, with the bundled
// preset (params/phase/schreiber2019.json: 4 harmonics). Goal: under 100 ns per step.
// Run: ./build/bench/tandem_bench --benchmark_filter=Phase
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "tandem/core/phase.hpp"
#include "tandem/io/params_phase.hpp"

namespace {

template <typename S>
void BM_PhaseStep(benchmark::State& state) {
  const tandem::PhaseParams<S> p =
      tandem::io::load_phase<S>(std::string(TANDEM_SOURCE_DIR) + "/params/phase/schreiber2019.json").params;
  tandem::PhaseState<S> s;
  tandem::phase_reset(p, s);
  // Precomputed gait (T = 1.05 s at 100 Hz; 2100 samples = 20 strides) so that the loop measures the
  // step only. Timestamps restart with a reset every 2100 x 50 samples (float keeps 10 ms steps exact
  // enough for about 1000 s).
  constexpr int kN = 2100, kRestart = kN * 50;
  std::vector<tandem::Sample<S>> in(kN);
  for (int i = 0; i < kN; ++i) {
    const double t = i * 0.01, ph = std::fmod(t, 1.05) / 1.05;
    in[static_cast<std::size_t>(i)].thigh_angle = S((4 + 20 * std::cos(2 * M_PI * ph)) * M_PI / 180);
    in[static_cast<std::size_t>(i)].load_fz = S((ph < 0.62 ? 700.0 : 0.0) + 1.5 * std::sin(0.7 * i));
    in[static_cast<std::size_t>(i)].motor_angle = S(50 * (0.35 + 0.3 * std::sin(2 * M_PI * ph)));
  }
  std::uint32_t seq = 0;
  int ready = 0;
  for (auto _ : state) {
    if (seq == kRestart) {
      tandem::phase_reset(p, s);
      seq = 0;
    }
    tandem::Sample<S>& x = in[seq % kN];
    x.t = S(seq * 0.01);
    x.seq = seq++;
    auto c = tandem::phase_step(p, s, x);
    ready += !(c.faults & tandem::kFaultNotReady);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  state.counters["ready_fraction"] = double(ready) / double(state.iterations());
  state.counters["faulty_fraction"] = double(s.counters.faulty_steps) / double(s.counters.steps ? s.counters.steps : 1);
}

BENCHMARK_TEMPLATE(BM_PhaseStep, float);
BENCHMARK_TEMPLATE(BM_PhaseStep, double);

}  // namespace
