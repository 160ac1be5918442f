// Replay metrics on a long run: add_run_metrics() (every tracking, per-cycle and peak-flexion metric
// `tandem replay` and `tandem eval` compute) and its two per-cycle parts on their own, over a run of
// 205,000 samples with about 2,100 gait cycles of the prosthetic side. The run is the bundled
// Plug-in-Gait trial (PiG_Motion3_FF, 293 samples at 100 Hz, right leg sound) tiled 700 times on one
// continuous clock with its events shifted along, replayed once through the CLME preset (outside the
// timed loop). Run: ./build/bench/tandem_bench --benchmark_filter=ReplayMetrics
#include <benchmark/benchmark.h>

#include <string>

#include "tandem/eval/replay_trial.hpp"

namespace {

constexpr int kTiles = 700;

tandem::eval::ReplayInputs tiled_inputs() {
  const std::string root = TANDEM_SOURCE_DIR;
  tandem::eval::ReplayTrialOptions o;
  o.trial = root + "/data/btk_plugingait/PiG_Motion3_FF_angles.csv";
  o.sound_side = 'R';
  const tandem::eval::ReplayInputs one = tandem::eval::load_replay_trial(o);
  const Eigen::Index n = one.t.size();
  const double span = one.t(n - 1) - one.t(0) + (one.t(1) - one.t(0));
  tandem::eval::ReplayInputs in = one;
  in.events.clear();
  Eigen::VectorXd* series[] = {&in.sound_hip, &in.sound_knee, &in.sound_hip_velocity, &in.sound_knee_velocity,
                               &in.thigh, &in.load, &in.knee, &in.knee_velocity};
  const Eigen::VectorXd* src[] = {&one.sound_hip, &one.sound_knee, &one.sound_hip_velocity, &one.sound_knee_velocity,
                                  &one.thigh, &one.load, &one.knee, &one.knee_velocity};
  in.t.resize(n * kTiles);
  for (auto* s : series) s->resize(n * kTiles);
  in.sound_hip_accel.resize(0);
  in.sound_knee_accel.resize(0);
  in.progression.resize(0);
  for (int k = 0; k < kTiles; ++k) {
    in.t.segment(k * n, n) = one.t.array() + k * span;
    for (std::size_t c = 0; c < std::size(series); ++c) series[c]->segment(k * n, n) = *src[c];
    for (tandem::eval::GaitEvent e : one.events) {
      e.t += k * span;
      in.events.push_back(e);
    }
  }
  return in;
}

const tandem::io::RunRecord& long_run() {
  static const tandem::io::RunRecord r = [] {
    const std::string root = TANDEM_SOURCE_DIR;
    auto rc = tandem::eval::load_replay_controller<double>(root + "/params/clme/vallery2009_level.json");
    tandem::eval::ReplayMeta meta;
    meta.transmission_ratio = rc.transmission_ratio;
    return tandem::eval::replay(*rc.controller, tiled_inputs(), meta);
  }();
  return r;
}

std::string label(const tandem::io::RunRecord& r) {
  return std::to_string(r.series.rows()) + " samples, " + std::to_string(static_cast<long>(r.metrics.at("cycles"))) +
         " cycles";
}

void BM_ReplayMetricsAddRunMetrics(benchmark::State& state) {
  tandem::io::RunRecord r = long_run();
  for (auto _ : state) {
    tandem::eval::add_run_metrics(r);
    benchmark::DoNotOptimize(r.metrics);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * r.series.rows());
  state.counters["knee_cycle_rmse_mean_deg"] = r.metrics.at("knee_cycle_rmse_mean_deg");  // results unchanged
  state.counters["peak_flexion_error_deg"] = r.metrics.at("peak_flexion_error_deg");
  state.SetLabel(label(r));
}
BENCHMARK(BM_ReplayMetricsAddRunMetrics)->Unit(benchmark::kMillisecond);

std::vector<std::pair<double, double>> cycles_of(const tandem::io::RunRecord& r) {
  return tandem::eval::gait_cycles(tandem::eval::gait_events(r), 'L');  // prosthetic side: left
}

/// One per-cycle metric on its own: `metric(t, estimate, measured, cycles)` returns its mean.
template <typename Metric>
void BM_ReplayMetricsPerCycle(benchmark::State& state, Metric metric) {
  const tandem::io::RunRecord& r = long_run();
  const Eigen::VectorXd t = r.column("t_s"), e = r.column("ref_angle_deg"), x = r.column("knee_measured_deg");
  const auto cycles = cycles_of(r);
  for (auto _ : state) benchmark::DoNotOptimize(metric(t, e, x, cycles));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * t.size());
  state.SetLabel(label(r));
}
BENCHMARK_CAPTURE(BM_ReplayMetricsPerCycle, per_cycle_tracking,
                  [](const auto& t, const auto& e, const auto& x, const auto& c) {
                    return tandem::eval::per_cycle_tracking(t, e, x, c).rmse_mean;
                  })
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReplayMetricsPerCycle, peak_flexion_error,
                  [](const auto& t, const auto& e, const auto& x, const auto& c) {
                    return tandem::eval::peak_flexion_error(t, e, x, c).mean_peak_error;
                  })
    ->Unit(benchmark::kMillisecond);

}  // namespace
