// MLCM training on marker strides: the lag search on one real stride, and cross-validation at 32x
// the Schreiber 2019 strides (1,280 groups; the shared data set has 40 whole strides).
//
// The real strides are the 6 of the three bundled Schreiber C3D files (data/schreiber2019_subset,
// the marker angles and stride groups of `tandem fit mlcm --c3d`, thigh inclination, 100 samples per
// stride). The 1,280 groups repeat them with deterministic perturbations (period and speed +-15 %,
// hip and knee amplitude +-5 % and offset +-2 deg, +-0.3 deg of sample noise; mt19937 seed 12) and are
// split into 10 synthetic subjects of 128 strides: `--cv --cv-by subject` on 10 subjects. The
// leave-one-group-out case (every group its own fold) runs at 40 and 80 groups. Each CV benchmark
// reports the peak heap held during one call and its allocation count (bench/heap_stats.hpp).
// Run: ./build/bench/tandem_bench --benchmark_filter='MlcmLagSearch|MlcmCv'
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "heap_stats.hpp"
#include "tandem/fit/cross_validation.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/fit/mlcm_strides.hpp"

namespace {

const std::vector<tandem::fit::MlcmGroup>& real_strides() {
  static const std::vector<tandem::fit::MlcmGroup> g = [] {
    const std::string d = std::string(TANDEM_SOURCE_DIR) + "/data/schreiber2019_subset/";
    std::vector<tandem::fit::MlcmGroup> out;
    for (const char* f : {"2014001_C4_05.c3d", "2014001_C5_01.c3d", "2014004_C4_02.c3d"}) {
      auto s = tandem::fit::mlcm_groups_from_strides(tandem::io::sagittal_from_markers(tandem::io::read_c3d(d + f)));
      out.insert(out.end(), s.begin(), s.end());
    }
    return out;
  }();
  return g;
}

/// `n` groups from the real strides, perturbed deterministically; keys: 10 subjects of n/10 groups.
std::vector<tandem::fit::MlcmGroup> synthetic_strides(int n, std::vector<std::string>* subjects) {
  const auto& real = real_strides();
  std::mt19937 rng(12);
  auto u = [&rng] { return 2.0 * static_cast<double>(rng()) / 4294967296.0 - 1.0; };  // [-1, 1), portable
  std::vector<tandem::fit::MlcmGroup> out;
  for (int i = 0; i < n; ++i) {
    tandem::fit::MlcmGroup g = real[static_cast<std::size_t>(i) % real.size()];
    g.label = std::string("s").append(std::to_string(i));  // (not "s" + ...: GCC 12 -Wrestrict false positive)
    g.period_s *= 1 + 0.15 * u();
    g.speed_ms *= 1 + 0.15 * u();
    const double hs = 1 + 0.05 * u(), ho = tandem::deg2rad(2 * u()), ks = 1 + 0.05 * u(), ko = tandem::deg2rad(2 * u());
    for (Eigen::Index k = 0; k < g.hip_rad.size(); ++k) {
      g.hip_rad(k) = hs * g.hip_rad(k) + ho + tandem::deg2rad(0.3 * u());
      g.knee_rad(k) = ks * g.knee_rad(k) + ko + tandem::deg2rad(0.3 * u());
    }
    out.push_back(std::move(g));
    if (subjects) subjects->push_back(std::string("subject").append(std::to_string(i / (n / 10))));
  }
  return out;
}

void BM_MlcmLagSearchRealStride(benchmark::State& state) {
  const tandem::fit::MlcmGroup& g = real_strides().front();
  const int sub = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto s = tandem::fit::search_lag(g, tandem::fit::MlcmRanges{}, sub);
    benchmark::DoNotOptimize(s.lag_samples);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * g.hip_rad.size() * sub);  // candidate lags
  state.SetLabel(g.label + ", " + std::to_string(g.hip_rad.size()) + " samples, lag step dt/" + std::to_string(sub));
}
BENCHMARK(BM_MlcmLagSearchRealStride)->Arg(1)->Arg(4)->Arg(10)->Unit(benchmark::kMicrosecond);

void report_heap(benchmark::State& state, const std::vector<tandem::fit::MlcmGroup>& gs,
                 const std::vector<std::string>* keys) {
  tandem::bench::HeapStats h;
  const auto r = tandem::fit::cross_validate_mlcm(gs, tandem::fit::MlcmRanges{}, {}, keys);
  state.counters["peak_heap_MB"] = static_cast<double>(h.peak_bytes()) / 1e6;
  state.counters["allocs"] = static_cast<double>(h.allocations());
  state.counters["cv_rmse_deg"] = r.rmse_deg;
}

void BM_MlcmCvSchreiber32xBySubject(benchmark::State& state) {
  std::vector<std::string> keys;
  const auto gs = synthetic_strides(1280, &keys);
  for (auto _ : state) {
    auto r = tandem::fit::cross_validate_mlcm(gs, tandem::fit::MlcmRanges{}, {}, &keys);
    benchmark::DoNotOptimize(r.rmse_deg);
  }
  report_heap(state, gs, &keys);
  state.SetLabel("1280 groups x 100 samples, 10 subject folds");
}
BENCHMARK(BM_MlcmCvSchreiber32xBySubject)->Unit(benchmark::kMillisecond);

void BM_MlcmCvLeaveOneGroupOut(benchmark::State& state) {
  const auto gs = synthetic_strides(static_cast<int>(state.range(0)), nullptr);
  for (auto _ : state) {
    auto r = tandem::fit::cross_validate_mlcm(gs, tandem::fit::MlcmRanges{}, {});
    benchmark::DoNotOptimize(r.rmse_deg);
  }
  report_heap(state, gs, nullptr);
  state.SetLabel(std::to_string(gs.size()) + " groups x 100 samples, one fold per group");
}
BENCHMARK(BM_MlcmCvLeaveOneGroupOut)->Arg(40)->Arg(80)->Unit(benchmark::kMillisecond);

}  // namespace
