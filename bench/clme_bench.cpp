// One CLME step (regression + Kalman filter + position controller) per iteration, float and double.
// Goal (issue 2): under 100 ns per step on the project machine. Run: ./build/bench/tandem_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>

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

// The Kalman step alone (time-varying gain, order 2, the level preset's noises): the fixed-size path
// (kalman_step, <S, false>) against the generic max-size reference it replaced (kalman_step_generic,
// <S, true>), same inputs.
template <typename S, bool kGeneric>
void BM_ClmeKalmanStepTimeVarying(benchmark::State& state) {
  const auto loaded = tandem::io::load_clme<S>(std::string(TANDEM_SOURCE_DIR) + "/params/clme/vallery2009_level.json");
  tandem::KalmanParams<S> p = loaded.params.kalman[0];
  p.mode = tandem::KalmanGainMode::kTimeVarying;
  p.gate_chi2 = std::numeric_limits<S>::infinity();  // every sample updates
  tandem::KalmanState<S> s;
  constexpr int kN = 1024;
  static tandem::KfVec<S> z[kN];
  for (int i = 0; i < kN; ++i) {
    const double t = i * 0.001, w = 2 * M_PI / 1.1;
    z[i].resize(2);
    z[i] << S(0.6 + 0.5 * std::sin(w * t)), S(0.5 * w * std::cos(w * t));
  }
  std::uint32_t n = 0;
  for (auto _ : state) {
    const S dt = S(0.001) * (S(1) + S(1e-3) * S(n & 7));  // recorded-like, not constant
    const std::uint32_t f = kGeneric ? tandem::kalman_step_generic(p, s, z[n & (kN - 1)], dt)
                                     : tandem::kalman_step(p, s, z[n & (kN - 1)], dt);
    benchmark::DoNotOptimize(f);
    ++n;
  }
}
BENCHMARK_TEMPLATE(BM_ClmeKalmanStepTimeVarying, float, false);
BENCHMARK_TEMPLATE(BM_ClmeKalmanStepTimeVarying, float, true);
BENCHMARK_TEMPLATE(BM_ClmeKalmanStepTimeVarying, double, false);
BENCHMARK_TEMPLATE(BM_ClmeKalmanStepTimeVarying, double, true);

BENCHMARK_TEMPLATE(BM_ClmeStep, float)->ArgName("steady_state")->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_ClmeStep, double)->ArgName("steady_state")->Arg(0)->Arg(1);

}  // namespace
