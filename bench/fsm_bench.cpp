// One FSM impedance-controller step (load-cell monitor + transitions + joint impedance) per
// iteration, float and double, on a precomputed gait-like input that cycles through all four phases.
// Goal: under 100 ns per step. Run: ./build/bench/tandem_bench --benchmark_filter=Fsm
#include <benchmark/benchmark.h>

#include <cmath>

#include "tandem/io/params_fsm.hpp"

namespace {

template <typename S>
void BM_FsmStep(benchmark::State& state) {
  const auto loaded = tandem::io::load_fsm<S>(std::string(TANDEM_SOURCE_DIR) + "/params/fsm/default_knee.json");
  const tandem::FsmParams<S>& p = loaded.params;
  tandem::FsmState<S> s;
  // 1 s gait cycle at 1 kHz: stance 0-0.6 s (load 0 -> 800 N -> 0), swing 0.6-1 s; the knee flexes
  // to about 60 deg in swing. Velocities are the derivative of the angle.
  constexpr int kN = 1024;
  static tandem::Sample<S> in[kN];
  for (int i = 0; i < kN; ++i) {
    const double t = i / double(kN), pi = 3.14159265358979;
    const double load = t < 0.6 ? 800 * std::sin(pi * t / 0.6) : 0.0;
    const double knee = t < 0.6 ? 5 + 10 * std::sin(pi * t / 0.3) * (t < 0.3) : 5 + 55 * std::sin(pi * (t - 0.6) / 0.4);
    const double dknee =
        t < 0.6 ? (t < 0.3 ? 10 * (pi / 0.3) * std::cos(pi * t / 0.3) : 0.0) : 55 * (pi / 0.4) * std::cos(pi * (t - 0.6) / 0.4);
    in[i].load_fz = S(load + 3 * std::sin(i * 0.7));  // a little noise, as from a live load cell
    in[i].motor_angle = S(knee * pi / 180 * 50);
    in[i].motor_velocity = S(dknee * pi / 180 * 50);
  }
  // Time restarts (with a state reset) every 2^20 steps so that float timestamps keep 1 ms
  // resolution (at 1048 s a float still resolves 0.12 ms).
  std::uint32_t seq = 0;
  for (auto _ : state) {
    const std::uint32_t k = seq & 0xFFFFFu;
    if (k == 0) tandem::fsm_reset(s);
    tandem::Sample<S>& x = in[seq & (kN - 1)];
    x.t = S(k * 0.001);
    x.seq = seq++;
    auto c = tandem::fsm_step(p, s, x);
    benchmark::DoNotOptimize(c);
  }
  state.counters["transitions"] = double(s.transitions);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

BENCHMARK_TEMPLATE(BM_FsmStep, float);
BENCHMARK_TEMPLATE(BM_FsmStep, double);

}  // namespace
