// One CLME step (regression + Kalman filter + position controller) per iteration, float and double.
// Goal (issue 2): under 100 ns per step on the project machine. Run: ./build/bench/tandem_bench
#include <benchmark/benchmark.h>

#include <cmath>

#include "tandem/io/params.hpp"

namespace {

template <typename S>
void BM_ClmeStep(benchmark::State& state) {
  const auto loaded = tandem::io::load_clme<S>(std::string(TANDEM_SOURCE_DIR) + "/params/clme/vallery2009_level.json");
  auto p = loaded.params;
  p.kalman[0].mode = state.range(0) ? tandem::KalmanGainMode::kSteadyState : tandem::KalmanGainMode::kTimeVarying;
  if (!p.configure().ok()) {
    state.SkipWithError("configure failed");
    return;
  }
  tandem::ClmeState<S> s;
  // Precomputed gait-like inputs so that the loop measures the step only.
  constexpr int kN = 1024;
  static tandem::Sample<S> in[kN];
  for (int i = 0; i < kN; ++i) {
    const double t = i * 0.001, w = 2 * M_PI / 1.1;
    in[i].human_angle[0] = S(0.35 * std::sin(w * t));
    in[i].human_velocity[0] = S(0.35 * w * std::cos(w * t));
    in[i].human_angle[1] = S(0.5 + 0.45 * std::sin(w * t + 1));
    in[i].human_velocity[1] = S(0.45 * w * std::cos(w * t + 1));
    in[i].motor_angle = S(91 * 0.3);
  }
  std::uint32_t seq = 0;
  for (auto _ : state) {
    tandem::Sample<S>& x = in[seq & (kN - 1)];
    x.t = S(seq * 0.001);
    x.seq = seq++;
    auto c = tandem::clme_step(p, s, x);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

BENCHMARK_TEMPLATE(BM_ClmeStep, float)->ArgName("steady_state")->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_ClmeStep, double)->ArgName("steady_state")->Arg(0)->Arg(1);

}  // namespace
