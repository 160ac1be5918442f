#include "tandem/runtime/runner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "io/temp_files.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/table.hpp"
#include "tandem/runtime/hal.hpp"
#include "tandem/sim/scenarios.hpp"
#include "test_util.hpp"

namespace tandem::runtime {
namespace {

std::string tmp(const std::string& name) {
  return test::temp_path(name);
}
std::string bytes_of(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), {});
}

RunConfig sim_config(const std::string& log) {
  RunConfig c;
  c.params = test::repo_path("params/clme/vallery2009_level.json");
  c.trial_csv = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");
  c.rate_hz = 1000;
  c.duration_s = 4;  // longer than the 2.9 s trial: it repeats
  c.virtual_clock = true;
  c.log_path = log;
  return c;
}

TEST(Run, VirtualClockRunsTwiceGiveBitIdenticalLogs) {
  const RunSummary a = run(sim_config(tmp("a.tlog")));
  const RunSummary b = run(sim_config(tmp("b.tlog")));
  EXPECT_EQ(a.ticks, 4000u);
  EXPECT_EQ(a.log_dropped, 0u);
  EXPECT_EQ(a.log_records, a.ticks + a.fault_events);
  const std::string ba = bytes_of(tmp("a.tlog")), bb = bytes_of(tmp("b.tlog"));
  ASSERT_EQ(ba.size(), 256u + a.log_records * 312u);
  EXPECT_TRUE(ba == bb) << "two virtual-clock runs differ";
  const Log log = read_log(tmp("a.tlog"));
  EXPECT_STREQ(log.header.backend, "sim");
  EXPECT_STREQ(log.header.controller, "clme");
  EXPECT_EQ(log.header.flags, kLogFlagVirtualClock | kLogFlagProstheticRight);  // the default side: right
  EXPECT_EQ(log_prosthetic_side(log.header), io::Side::kRight);
  // the supervisor's guarantees hold on the logged commands, and time is the tick's nominal time
  std::uint64_t k = 0;
  for (const LogRecord& r : log.records) {
    if (r.kind != 0) continue;
    ASSERT_TRUE(std::isfinite(r.torque));
    ASSERT_LE(std::fabs(r.torque), 110.0);
    ASSERT_EQ(r.tick, k);
    ASSERT_EQ(r.t, static_cast<double>(k) / 1000.0);
    ASSERT_EQ(r.seq, k);
    ++k;
  }
  EXPECT_EQ(k, 4000u);
  EXPECT_GT(a.max_abs_torque, 0.0) << "the supervisor was enabled: the controller drives the knee";
}

TEST(Run, ReplayOfASimLogReproducesEveryTorqueBitExactly) {
  const std::string in = tmp("replay_in.tlog"), out = tmp("replay_out.tlog");
  const RunSummary a = run(sim_config(in));
  RunConfig r;
  r.params = test::repo_path("params/clme/vallery2009_level.json");
  r.backend = "replay";
  r.input_log = in;
  r.rate_hz = 0;      // the log's
  r.duration_s = -1;  // the whole log
  r.virtual_clock = true;
  r.log_path = out;
  const RunSummary b = run(r);
  EXPECT_EQ(b.replay_samples, a.ticks);
  EXPECT_EQ(b.ticks, a.ticks);
  EXPECT_EQ(b.replay_mismatches, 0u) << "first at " << b.replay_first_mismatch;
  // the replayed log has the same tick records (the header differs: backend "replay")
  const Log la = read_log(in), lb = read_log(out);
  ASSERT_EQ(la.records.size(), lb.records.size());
  for (std::size_t i = 0; i < la.records.size(); ++i)
    ASSERT_EQ(std::memcmp(&la.records[i], &lb.records[i], sizeof(LogRecord)), 0) << "record " << i;
}

TEST(Run, ReplayDetectsADifferentController) {
  const std::string in = tmp("replay_in2.tlog");
  RunConfig c = sim_config(in);
  c.duration_s = 2;
  (void)run(c);
  RunConfig r;
  r.params = test::repo_path("params/clme/vallery2009_stair_ascent.json");  // another mapping
  r.backend = "replay";
  r.input_log = in;
  r.rate_hz = 0;
  r.duration_s = -1;
  r.virtual_clock = true;
  const RunSummary b = run(r);
  EXPECT_GT(b.replay_mismatches, 0u);
  EXPECT_GE(b.replay_first_mismatch, 0);
}

TEST(Run, SupervisorWithAnotherGearRatioThanTheControllerIsRejected) {
  RunConfig c = sim_config("");
  c.supervisor = test::repo_path("params/supervisor/lv2024_knee.json");  // ratio 50; the CLME preset: 91
  try {
    (void)run(c);
    ADD_FAILURE() << "accepted";
  } catch (const io::ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("supervisor.gear_ratio"), std::string::npos) << e.what();
  }
}

TEST(Run, BadOptionsGiveClearErrors) {
  RunConfig c = sim_config("");
  c.backend = "hardware";
  EXPECT_THROW((void)run(c), std::invalid_argument);
  c = sim_config("");
  c.backend = "replay";
  EXPECT_THROW((void)run(c), std::invalid_argument);  // no input log
  c.input_log = tmp("missing.tlog");
  EXPECT_THROW((void)run(c), io::DataError);
  c = sim_config("");
  c.trial_csv = tmp("missing.csv");
  EXPECT_THROW((void)run(c), io::DataError);
}

// The control thread's whole path (loop dispatch, sim backend, supervised CLME, log push) allocates
// nothing once running: counted from tick 10 to tick 1990 of a virtual-clock loop.
TEST(Run, ControlThreadTickPathDoesNotAllocate) {
  auto stack = make_controller_stack(test::repo_path("params/clme/vallery2009_level.json"), 1000);
  stack->supervised.enable();
  SimBackendConfig sc;
  sc.trial_csv = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");
  sc.actuator.transmission_ratio = stack->transmission_ratio;
  SimBackend be(sc);
  LogWriter w(tmp("alloc.tlog"), make_header(1000, true, "clme", "sim", "", ""));
  LoopConfig lc;
  lc.duration_s = 2;
  lc.virtual_clock = true;
  Loop loop(lc);
  std::optional<test::AllocationCounter> counter;
  std::size_t allocations = 99999;
  std::uint32_t seq = 0;
  loop.add_task("control", 1, [&](const Tick& tk) {
    if (tk.index == 10) counter.emplace();
    be.begin_tick(tk.t);
    const Sample<double> in = be.read_sample(tk.t, seq++);
    const Command<double> c = stack->supervised.step(in);
    be.actuator().command(c.torque);
    LogRecord r;
    fill_sample(r, in);
    fill_command(r, c);
    (void)w.push(r);
    if (tk.index == 1990) {
      allocations = counter->count();
      counter.reset();
    }
    return true;
  });
  loop.add_task("slow", 10, [&](const Tick&) {
    FaultLogEntry<double> e;
    while (stack->supervised.supervisor().log.pop(e)) {
    }
    return true;
  });
  (void)loop.run();
  w.close();
  EXPECT_EQ(allocations, 0u);
}

#ifdef TANDEM_CLI
TEST(Run, CommandLineRunsAndWritesAReadableLog) {
  const std::string log = tmp("cli.tlog"), out = tmp("cli.json");
  // a copy of the preset that also accepts 500 Hz (the preset itself declares 1 kHz only)
  const std::string params = tmp("clme_500.json");
  {
    std::string text = bytes_of(test::repo_path("params/clme/vallery2009_level.json"));
    const std::string key = "\"control_rate\": 1000,";
    ASSERT_NE(text.find(key), std::string::npos);
    text.replace(text.find(key), key.size(), key + " \"control_rate_range\": [500, 1000],");
    std::ofstream(params) << text;
  }
  const std::string cmd = std::string(TANDEM_CLI) + " run --params " + params +
                          " --rate 500 --duration 1 --virtual-clock --json --log " + log + " > " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string j = bytes_of(out);
  EXPECT_NE(j.find("\"steps\": 500"), std::string::npos) << j;
  EXPECT_NE(j.find("\"jitter_p999_ns\""), std::string::npos) << j;
  EXPECT_EQ(read_log(log).header.rate_hz, 500.0);
}
#endif

}  // namespace
}  // namespace tandem::runtime

namespace tandem::runtime {
namespace {

// `tandem run --backend sim` loads the prosthetic foot as `tandem sim` does: the same function
// (sim::stance_load_from_events) gives the backend's load and the recorded scenario's, and MLCM and
// the FSM see their heel strikes instead of ending faulted on a 0 N load cell.
TEST(RunSimLoad, TheSimBackendSynthesisesTheStanceLoadAsTandemSimDoes) {
  const std::string angles = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");
  const std::string events = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv");
  SimBackendConfig sc;
  sc.trial_csv = angles;  // its events are found beside it
  const SimBackend b(sc);
  EXPECT_EQ(b.events_file(), events);
  EXPECT_TRUE(b.warnings().empty());
  const io::Table tb = io::read_table(angles);
  const Eigen::VectorXd t = tb.column("time_s");
  const Eigen::VectorXd want = sim::stance_load_from_events(t, io::read_events_csv(events), 'R', 75);
  ASSERT_EQ(b.load().size(), want.size());
  EXPECT_EQ((b.load() - want).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(want.maxCoeff(), 800);  // 1.25 BW peaks of a 75 kg subject
  // the recorded scenario of `tandem sim` holds the same samples after its pre-roll
  sim::ScenarioOptions so;
  const sim::Scenario s = sim::scenario_recorded(angles, events, 'R', so);
  const Eigen::Index pre = s.t.size() - t.size();
  EXPECT_EQ((s.grf_y.tail(t.size()) - want).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(s.grf_y.head(pre).cwiseAbs().maxCoeff(), 0.0);

  for (const char* params : {"params/mlcm/lv2024_subject1.json", "params/fsm/default_knee.json"}) {
    RunConfig c;
    c.params = test::repo_path(params);
    c.trial_csv = angles;
    c.duration_s = 10;
    c.virtual_clock = true;
    const RunSummary r = run(c);
    const auto bit = [](std::uint32_t m) { int k = 0; while (!(m & (1u << k))) ++k; return k; };
    // a run of 1000 steps at 100 Hz: heel strikes arrive, the load cell is not stuck, no safe state
    EXPECT_LT(r.counters.count[bit(kFaultHeelStrikeMissing)], r.ticks / 10) << params;
    EXPECT_EQ(r.counters.count[bit(kFaultLoadCellStuck)], 0u) << params;
    EXPECT_NE(r.final_mode, SupervisorMode::kFaulted) << params;
  }
  // a trial without an events file: a warning, not a silent 0 N
  test::TempDir d;
  SimBackendConfig lone;
  lone.trial_csv = d.write("walk_angles.csv", test::slurp(angles));
  const SimBackend nb(lone);
  ASSERT_EQ(nb.warnings().size(), 1u);
  EXPECT_NE(nb.warnings()[0].find("no events file"), std::string::npos);
  EXPECT_EQ(nb.load().cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace tandem::runtime
