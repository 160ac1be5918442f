// CAN path costs (docs/can.md): the MIT codec alone, the CAN backend's own work per tick (drain and
// decode the reply, watchdogs, unwrap, encode and send the command) on the virtual bus against a
// responder that answers every command with a fixed reply (no plant), and the whole virtual stack
// per tick (backend + simulated AK80-9 with its plant + supervised CLME), as `tandem run` ticks it.
#include <benchmark/benchmark.h>

#include <memory>

#include "tandem/runtime/can_backend.hpp"
#include "tandem/runtime/control_tick.hpp"
#include "tandem/runtime/runner.hpp"

namespace {
using namespace tandem::runtime;

void BM_TmotorPackCommand(benchmark::State& st) {
  const tmotor::MitRanges& r = tmotor::find_model("AK80-9")->mit;
  tmotor::MitCommand c{0.3, -1.0, 0.0, 0.0, 2.0};
  for (auto _ : st) {
    c.t_ff += 1e-6;
    CanFrame f = tmotor::command_frame(r, 1, c);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_TmotorPackCommand);

void BM_TmotorUnpackReply(benchmark::State& st) {
  const tmotor::MitRanges& r = tmotor::find_model("AK80-9")->mit;
  CanFrame f = tmotor::reply_frame(r, 0, 1, 1.0, -2.0, 3.0, 40, 0);
  tmotor::MitReply rep;
  for (auto _ : st) {
    f.data[2] ^= 1;
    benchmark::DoNotOptimize(tmotor::unpack_reply(r, f, rep));
    benchmark::DoNotOptimize(rep);
  }
}
BENCHMARK(BM_TmotorUnpackReply);

/// Answers every frame for motor 1 with one fixed reply, 100 us after it arrived.
class Responder final : public VirtualNode {
 public:
  explicit Responder(VirtualCanBus& bus) : port_(bus.add_port("responder")) {
    reply_ = tmotor::reply_frame(tmotor::find_model("AK80-9")->mit, 0, 1, 0.5, 0.1, 0.2, 35, 0);
    bus.add_node(this);
  }
  void advance_to(std::int64_t t) override {
    CanFrame f;
    while (port_.receive_by(f, t) == CanStatus::kOk) {
      reply_.data[2] ^= 1;  // a slowly changing position
      port_.send_at(reply_, f.t_ns + 100000 <= t ? f.t_ns + 100000 : t);
    }
  }

 private:
  VirtualCanPort& port_;
  CanFrame reply_;
};

void BM_CanBackendTickOwnWork(benchmark::State& st) {
  VirtualCanBus bus;
  Responder resp(bus);
  VirtualCanPort& port = bus.add_port("tandem");
  CanBackendConfig cc;
  cc.transmission_ratio = 83.0 / 18.0;
  CanBackend be(cc, port, nullptr, false, &bus);
  std::uint64_t k = 0;
  double a = 0, v = 0;
  for (auto _ : st) {
    be.begin_tick(static_cast<double>(k++) / 1000.0);
    benchmark::DoNotOptimize(be.encoder().read(a, v));
    be.actuator().command_full({3.0, 1.0});
  }
  if (be.stats().faults_seen) st.SkipWithError("device faults in the benchmark");
}
BENCHMARK(BM_CanBackendTickOwnWork);

void BM_CanVirtualSupervisedClmeTick(benchmark::State& st) {
  auto stack = make_controller_stack(TANDEM_SOURCE_DIR "/params/clme/vallery2009_level_ak80-9.json", 1000);
  CanBackendConfig cc;
  cc.transmission_ratio = stack->transmission_ratio;
  cc.trial_csv = TANDEM_SOURCE_DIR "/data/btk_plugingait/PiG_Motion3_FF_angles.csv";
  CanBackend be(cc);
  stack->supervised.enable();
  ControlTicker ticker(be, stack->supervised);
  std::uint32_t k = 0;
  for (auto _ : st) {
    ticker.tick(k / 1000.0, k);
    ++k;
    benchmark::DoNotOptimize(ticker.command());
  }
  if (be.stats().faults_seen) st.SkipWithError("device faults in the benchmark");
}
BENCHMARK(BM_CanVirtualSupervisedClmeTick);

}  // namespace
