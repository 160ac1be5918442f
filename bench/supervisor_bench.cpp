// Safety supervisor cost: one supervise() call per iteration (limits, plausibility, i^2 t, rate limit)
// on a gait-like encoder stream with proposed torques that hit the soft limits, the torque limit and
// the rate limit; float and double. Run: ./build/bench/tandem_bench --benchmark_filter=Supervis
#include <benchmark/benchmark.h>

#include <cmath>

#include "tandem/core/supervisor.hpp"

namespace {

template <typename S>
void BM_Supervise(benchmark::State& state) {
  tandem::SupervisorParams<S> p;
  p.soft_start_time = S(0);
  if (!p.validate().ok()) {
    state.SkipWithError("validate failed");
    return;
  }
  tandem::SupervisorState<S> s;
  tandem::supervisor_enable(s);
  // Precomputed inputs so that the loop measures supervise() only. The knee sweeps -8..118 deg (both
  // soft zones) at 100 Hz; the proposed torque swings +-150 N m (torque and rate limits active).
  constexpr int kN = 1024;
  static tandem::Sample<S> in[kN];
  static tandem::Command<S> prop[kN];
  const double w = 2 * M_PI * 9 / (kN * 0.01);  // 9 gait cycles of 1.14 s per table: no jump at the wrap
  for (int i = 0; i < kN; ++i) {
    const double t = i * 0.01;
    in[i].motor_angle = S(50 * (0.96 + 1.1 * std::sin(w * t)));
    in[i].motor_velocity = S(50 * 1.1 * w * std::cos(w * t));
    prop[i].torque = S(150 * std::sin(3 * w * t));
  }
  std::uint32_t seq = 0;
  for (auto _ : state) {
    tandem::Sample<S>& x = in[seq & (kN - 1)];
    x.t = S(seq * 0.01);
    x.seq = seq;
    auto c = tandem::supervise(p, s, x, prop[seq & (kN - 1)]);
    ++seq;
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

BENCHMARK_TEMPLATE(BM_Supervise, float);
BENCHMARK_TEMPLATE(BM_Supervise, double);

}  // namespace

#include "tandem/core/supervised_controller.hpp"

namespace {

// A controller of negligible cost, so that the chain benchmark measures the chain and the supervisor.
template <typename S>
class ConstController final : public tandem::Controller<S> {
 public:
  const char* name() const override { return "const"; }
  void reset() override {}
  tandem::Command<S> step(const tandem::Sample<S>& in) override {
    tandem::Command<S> c;
    c.torque = S(0.01) * in.motor_angle;
    return c;
  }
  const tandem::FaultCounters& counters() const override { return counters_; }

 private:
  tandem::FaultCounters counters_;
};

// SupervisedController::step with two trivial controllers in hot standby: the chain's own overhead
// (two virtual steps, health timers, offset) plus supervise().
template <typename S>
void BM_SupervisedChain(benchmark::State& state) {
  ConstController<S> a, b;
  tandem::Controller<S>* chain[] = {&a, &b};
  tandem::SupervisorParams<S> p;
  p.soft_start_time = S(0);
  tandem::SupervisedController<S> sc;
  if (!sc.configure(p, tandem::FallbackParams<S>{}, chain, 2).ok()) {
    state.SkipWithError("configure failed");
    return;
  }
  sc.enable();
  constexpr int kN = 1024;
  static tandem::Sample<S> in[kN];
  const double w = 2 * M_PI * 9 / (kN * 0.01);
  for (int i = 0; i < kN; ++i) {
    const double t = i * 0.01;
    in[i].motor_angle = S(50 * (0.96 + 1.1 * std::sin(w * t)));
    in[i].motor_velocity = S(50 * 1.1 * w * std::cos(w * t));
  }
  std::uint32_t seq = 0;
  for (auto _ : state) {
    tandem::Sample<S>& x = in[seq & (kN - 1)];
    x.t = S(seq * 0.01);
    x.seq = seq++;
    auto c = sc.step(x);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

BENCHMARK_TEMPLATE(BM_SupervisedChain, float);
BENCHMARK_TEMPLATE(BM_SupervisedChain, double);

}  // namespace
