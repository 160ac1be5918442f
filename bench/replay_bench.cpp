// Replay throughput (issue 5): samples per second of eval::replay_samples (reset + one real step()
// per recorded sample, through the common Controller<S> interface) for every controller preset, in
// float and double. The samples are prepared once from the bundled Plug-in-Gait trial
// (PiG_Motion3_FF, 293 samples at 100 Hz, right leg sound); no file I/O inside the timed loop.
// Goal: > 10 M samples/s on one core. Run: ./build/bench/tandem_bench --benchmark_filter=Replay
#include <benchmark/benchmark.h>

#include "tandem/eval/replay_trial.hpp"

namespace {

const char* kParams[] = {"params/clme/vallery2009_level.json", "params/mlcm/lv2024_subject1.json",
                         "params/fsm/default_knee.json"};

template <typename S>
void BM_Replay(benchmark::State& state) {
  const std::string root = TANDEM_SOURCE_DIR;
  auto rc = tandem::eval::load_replay_controller<S>(root + "/" + kParams[state.range(0)]);
  tandem::eval::ReplayTrialOptions o;
  o.trial = root + "/data/btk_plugingait/PiG_Motion3_FF_angles.csv";
  o.sound_side = 'R';
  o.hip_angle_def = rc.info.hip_angle_def;
  const auto in = tandem::eval::make_samples<S>(tandem::eval::load_replay_trial(o), rc.transmission_ratio);
  std::vector<tandem::Command<S>> out(in.size());
  for (auto _ : state) {
    tandem::eval::replay_samples(*rc.controller, in, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(in.size()));
  state.SetLabel(rc.info.method + " " + rc.info.name);
}

BENCHMARK_TEMPLATE(BM_Replay, float)->ArgName("controller")->DenseRange(0, 2);
BENCHMARK_TEMPLATE(BM_Replay, double)->ArgName("controller")->DenseRange(0, 2);

}  // namespace
