// The whole MLCM fit (lag search per group, Phi by QR, Eq. 9 by QR) on 15 speed groups x 100
// samples (one cycle each, the Moissenet layout: 101 samples with the closing 100 % dropped), at the
// sample resolution and at finer lag resolutions (dt/4, dt/10). Goal: under one second.
// Run: ./build/bench/tandem_bench --benchmark_filter=MlcmFit
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "tandem/fit/mlcm_fit.hpp"

namespace {

std::vector<tandem::fit::MlcmGroup> groups15() {
  const tandem::MlcmMapping<double> m;  // the paper's Phi
  const double pi = 3.14159265358979323846;
  std::vector<tandem::fit::MlcmGroup> gs;
  for (int s = 0; s < 15; ++s) {
    tandem::fit::MlcmGroup g;
    g.speed_ms = 0.3 + 0.15 * s;
    g.period_s = 1.55 - 0.066 * s;
    const int n = 100, lag = 20 + s % 7;
    g.hip_rad.resize(n);
    g.knee_rad.resize(n);
    auto hip = [&](double ph) {
      return tandem::deg2rad(8 + 20 * std::cos(2 * pi * ph) + 4 * std::sin(4 * pi * ph + 0.5));
    };
    for (int i = 0; i < n; ++i) {
      g.hip_rad(i) = hip(static_cast<double>(i) / n);
      g.knee_rad(i) = tandem::mlcm_map(m, hip(static_cast<double>(i - lag) / n), g.speed_ms);
    }
    gs.push_back(g);
  }
  return gs;
}

void BM_MlcmFit15Groups(benchmark::State& state) {
  const auto gs = groups15();
  tandem::fit::MlcmFitOptions o;
  o.lag_subdivisions = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto r = tandem::fit::fit_mlcm(gs, tandem::fit::MlcmRanges{}, o);
    benchmark::DoNotOptimize(r.phi);
  }
  state.SetLabel("15 groups x 100 samples, lag step dt/" + std::to_string(o.lag_subdivisions));
}
BENCHMARK(BM_MlcmFit15Groups)->Arg(1)->Arg(4)->Arg(10)->Unit(benchmark::kMillisecond);

}  // namespace
