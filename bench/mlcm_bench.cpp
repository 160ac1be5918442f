// One MLCM step (hip averaging filter, heel-strike detector, gait estimators, delay line, mapping
// with reference velocity, stance/swing PD) per iteration, float and double.
// Goal: under 100 ns per step. Run: ./build/bench/tandem_bench --benchmark_filter=Mlcm
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "tandem/core/mlcm.hpp"
#include "tandem/io/params_mlcm.hpp"

namespace {

template <typename S>
void BM_MlcmStep(benchmark::State& state) {
  auto loaded = tandem::io::load_mlcm<S>(std::string(TANDEM_SOURCE_DIR) + "/params/mlcm/lv2024_subject1.json");
  tandem::MlcmParams<S> p = loaded.params;
  p.heel.fz0_mode = tandem::Fz0Mode::kFixed;  // walking from the first sample
  if (!p.configure().ok()) {
    state.SkipWithError("configure failed");
    return;
  }
  tandem::MlcmState<S> s;
  if (!tandem::mlcm_init(p, s).ok()) {
    state.SkipWithError("init failed");
    return;
  }
  // Precomputed gait (T = 1.1 s at 100 Hz: 110 samples per stride; 1100 samples = 10 strides) so
  // that the loop measures the step only; timestamps keep increasing.
  constexpr int kN = 1100;
  std::vector<tandem::Sample<S>> in(kN);
  for (int i = 0; i < kN; ++i) {
    const double t = i * 0.01, ph = std::fmod(t, 1.1) / 1.1;
    in[static_cast<std::size_t>(i)].thigh_angle = S((5 + 18 * std::cos(2 * M_PI * ph)) * M_PI / 180);
    in[static_cast<std::size_t>(i)].load_fz = S((ph < 0.6 ? 700.0 : 0.0) + 1.5 * std::sin(0.7 * i));
    in[static_cast<std::size_t>(i)].motor_angle = S(50 * 0.2);
  }
  std::uint32_t seq = 0;
  for (auto _ : state) {
    tandem::Sample<S>& x = in[seq % kN];
    x.t = S(seq * 0.01);
    x.seq = seq++;
    auto c = tandem::mlcm_step(p, s, x);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  state.counters["heel_strikes_seen"] = double(s.gait.cycles);
}

BENCHMARK_TEMPLATE(BM_MlcmStep, float);
BENCHMARK_TEMPLATE(BM_MlcmStep, double);

}  // namespace
