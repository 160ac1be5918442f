// The CLME fit (BLUE, Eq. 2-6, plus the residual covariance for the Kalman R) on 1,000,000 samples
// of the paper's layout (4 inputs: sound hip, knee, their velocities; 2 outputs: knee angle and
// velocity); and leave-one-subject-out on the same rows split into 10 subjects (10 fits on 900,000
// rows each). Goal (issue 4): the fit under one second.
// Run: ./build/bench/tandem_bench --benchmark_filter=ClmeFit
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "tandem/fit/cross_validation.hpp"

namespace {

std::vector<tandem::fit::ClmeTrialData> gait_rows(int subjects, int per_subject) {
  std::mt19937 rng(1);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<tandem::fit::ClmeTrialData> v;
  const double w = 2 * 3.14159265358979323846 / 1.1;
  for (int s = 0; s < subjects; ++s) {
    tandem::fit::ClmeTrialData t;
    t.subject = std::to_string(s);
    t.name = t.subject;
    t.t.resize(per_subject);
    t.H.resize(per_subject, 4);
    t.P.resize(per_subject, 2);
    for (int i = 0; i < per_subject; ++i) {
      const double x = 0.001 * i;
      t.t(i) = x;
      t.H(i, 0) = 0.35 * std::sin(w * x);
      t.H(i, 1) = 0.5 + 0.45 * std::sin(w * x + 1) + 0.1 * std::sin(2 * w * x);
      t.H(i, 2) = 0.35 * w * std::cos(w * x);
      t.H(i, 3) = 0.45 * w * std::cos(w * x + 1) + 0.2 * w * std::cos(2 * w * x);
      t.P(i, 0) = 0.6 + 0.4 * std::sin(w * x - 0.5) + 0.02 * nd(rng);
      t.P(i, 1) = 0.4 * w * std::cos(w * x - 0.5) + 0.2 * nd(rng);
    }
    v.push_back(std::move(t));
  }
  return v;
}

void BM_ClmeFit1MSamples(benchmark::State& state) {
  const auto trials = gait_rows(1, 1000000);
  for (auto _ : state) {
    auto r = tandem::fit::fit_clme(trials[0].H, trials[0].P, 2, 2, 1, 2);
    benchmark::DoNotOptimize(r.C);
  }
  state.SetLabel("1,000,000 samples, 4 inputs -> 2 outputs");
}
BENCHMARK(BM_ClmeFit1MSamples)->Unit(benchmark::kMillisecond);

void BM_ClmeFitLoso10Subjects1MSamples(benchmark::State& state) {
  const auto trials = gait_rows(10, 100000);
  for (auto _ : state) {
    auto r = tandem::fit::loso_clme(trials, tandem::fit::ClmeLayout{});
    benchmark::DoNotOptimize(r.scores.rmse);
  }
  state.SetLabel("10 subjects x 100,000 samples, 10 folds");
}
BENCHMARK(BM_ClmeFitLoso10Subjects1MSamples)->Unit(benchmark::kMillisecond);

}  // namespace
