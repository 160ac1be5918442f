// tandem_adversarial: the long form of the adversarial property test (docs/safety.md, "Measured").
// Runs >= 1e8 adversarial samples (tests/adversarial_stream.hpp) through the supervised controllers
// built as `tandem run` and the C ABI build them (runtime::make_controller_stack; the presets are
// copied with control_rate_range [min-rate, max-rate] so that every rate is accepted) and prints the
// number of steps that break the supervisor's per-step guarantee.
//
//   tandem_adversarial [--samples N] [--stream-length L] [--seed K] [--threads T]
//                      [--min-rate HZ] [--max-rate HZ] [--root DIR]
//
// Stream i uses controller i mod 5 (CLME level preset, MLCM subject 1, FSM default knee, the phase
// estimator preset, and the chain MLCM -> FSM behind one supervisor), supervisor variant (i / 5) mod 5 (the default rule
// without a supervisor file; the preset supervisor file of the controller's hardware; that file with
// the hold safe state and the safe-state estop action; with the zero-torque safe state; with the
// damping safe state and the safe-state estop action) and a rate drawn log-uniformly in
// [min-rate, max-rate]. Exit status 0 when no step broke the guarantee, 1 otherwise, 2 on bad usage.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "adversarial_stream.hpp"
#include "tandem/io/params.hpp"
#include "tandem/runtime/runner.hpp"

namespace {

using namespace tandem;
namespace fs = std::filesystem;

constexpr int kControllers = 5;
constexpr int kChain = 4;  // the chain MLCM -> FSM
constexpr int kVariants = 5;
const char* const kControllerNames[kControllers] = {"clme", "mlcm", "fsm", "phase", "chain mlcm->fsm"};
const char* const kVariantNames[kVariants] = {"default rule", "preset file", "hold + estop safe state",
                                              "zero-torque safe state", "damping + estop safe state"};

struct Files {
  std::string params[kControllers];     // controller file (the chain: its primary)
  std::string fallback;                 // the chain's fallback controller file
  std::string sup[kControllers][kVariants];  // "" = no supervisor file
};

std::string write_variant(const fs::path& dir, const std::string& base, const char* tag, const char* safe,
                          const char* estop) {
  std::ifstream f(base);
  nlohmann::json j = nlohmann::json::parse(f);
  j["supervisor"]["safe_state"] = safe;
  j["supervisor"]["estop_action"] = estop;
  const fs::path out = dir / (fs::path(base).stem().string() + "_" + tag + ".json");
  std::ofstream(out) << j.dump(2) << "\n";
  return out.string();
}

Files make_files(const std::string& root, const fs::path& tmp, double lo, double hi) {
  Files F;
  // the presets, declaring every rate of the run (the runtime refuses a rate a file does not declare)
  F.params[0] = adversarial::with_rate_range(root + "/params/clme/vallery2009_level.json", tmp, lo, hi);
  F.params[1] = adversarial::with_rate_range(root + "/params/mlcm/lv2024_subject1.json", tmp, lo, hi);
  F.params[2] = adversarial::with_rate_range(root + "/params/fsm/default_knee.json", tmp, lo, hi);
  F.params[3] = adversarial::with_rate_range(root + "/params/phase/schreiber2019.json", tmp, lo, hi);
  F.params[kChain] = F.params[1];
  F.fallback = F.params[2];
  for (int c = 0; c < kControllers; ++c) {
    const std::string base = root + (c == 0 ? "/params/supervisor/vallery2009_knee.json" : "/params/supervisor/lv2024_knee.json");
    F.sup[c][0] = "";
    F.sup[c][1] = base;
    F.sup[c][2] = write_variant(tmp, base, "hold", "hold", "safe_state");
    F.sup[c][3] = write_variant(tmp, base, "zero", "zero_torque", "zero_torque");
    F.sup[c][4] = write_variant(tmp, base, "damping", "damping", "safe_state");
  }
  return F;
}

struct Cell {
  adversarial::Counts k;
  adversarial::Violation first;
  double first_rate = 0;
  int first_variant = -1;
};

// One stream: builds the stack for (controller, variant, rate) and runs it.
void run_stream(const Files& F, int ctl, int var, double rate, std::uint64_t seed, std::uint64_t n, Cell& cell) {
  auto stack = runtime::make_controller_stack(F.params[ctl], rate, F.sup[ctl][var]);
  adversarial::Stream g(seed, rate, stack->transmission_ratio);
  adversarial::Violation v;
  if (ctl != kChain) {
    adversarial::run(stack->supervised, g, n, 1.0 / rate, cell.k, &v);
  } else {
    std::unique_ptr<Controller<double>> fb = io::load_controller<double>(F.fallback);
    Controller<double>* chain[2] = {stack->primary.get(), fb.get()};
    SupervisedController<double> sc;
    const Status st = sc.configure(stack->supervisor_params, FallbackParams<double>{}, chain, 2);
    if (!st.ok()) throw std::runtime_error(std::string("chain: ") + st.error);
    adversarial::run(sc, g, n, 1.0 / rate, cell.k, &v);
  }
  if (v.seen && !cell.first.seen) {
    cell.first = v;
    cell.first_rate = rate;
    cell.first_variant = var;
  }
}

int usage(const char* msg) {
  std::fprintf(stderr, "tandem_adversarial: %s\nusage: tandem_adversarial [--samples N] [--stream-length L] [--seed K] "
                       "[--threads T] [--min-rate HZ] [--max-rate HZ] [--root DIR]\n", msg);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  double samples_d = 1e8;
  std::uint64_t length = 20000, seed = 1;
  int threads = 1;
  double min_rate = 50, max_rate = 2000;
  std::string root = TANDEM_SOURCE_DIR;
  for (int a = 1; a < argc; ++a) {
    const std::string s = argv[a];
    if (a + 1 >= argc) return usage(("missing value after " + s).c_str());
    const char* v = argv[++a];
    char* end = nullptr;
    if (s == "--samples") samples_d = std::strtod(v, &end);
    else if (s == "--stream-length") length = std::strtoull(v, &end, 10);
    else if (s == "--seed") seed = std::strtoull(v, &end, 10);
    else if (s == "--threads") threads = static_cast<int>(std::strtol(v, &end, 10));
    else if (s == "--min-rate") min_rate = std::strtod(v, &end);
    else if (s == "--max-rate") max_rate = std::strtod(v, &end);
    else if (s == "--root") { root = v; continue; }
    else return usage(("unknown option " + s).c_str());
    if (end == v || *end != '\0') return usage(("bad value for " + s + ": " + v).c_str());
  }
  if (!(samples_d >= 1 && samples_d < 1e15) || length < 1 || threads < 1 || threads > 64 ||
      !(min_rate >= kControlRateMinHz && max_rate >= min_rate && max_rate <= kControlRateMaxHz))
    return usage("bad option value");
  const auto samples = static_cast<std::uint64_t>(samples_d);
  const std::uint64_t streams = (samples + length - 1) / length;

  const fs::path tmp = fs::temp_directory_path() / ("tandem_adversarial_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  Files F;
  try {
    F = make_files(root, tmp, min_rate, max_rate);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tandem_adversarial: %s\n", e.what());
    return 2;
  }

  std::printf("tandem_adversarial: %llu samples in %llu streams of %llu, rates %.0f..%.0f Hz (log-uniform), seed %llu, "
              "%d thread(s)\n",
              static_cast<unsigned long long>(streams * length), static_cast<unsigned long long>(streams),
              static_cast<unsigned long long>(length), min_rate, max_rate, static_cast<unsigned long long>(seed), threads);
  std::fflush(stdout);

  Cell cells[kControllers];
  std::mutex m;
  std::atomic<std::uint64_t> next{0};
  std::atomic<bool> failed{false};
  std::string error;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  auto worker = [&] {
    Cell local[kControllers];
    for (;;) {
      const std::uint64_t i = next.fetch_add(1);
      if (i >= streams || failed.load()) break;
      std::mt19937_64 r(seed * 0x9E3779B97F4A7C15ull + i);
      const double rate = std::exp(std::uniform_real_distribution<double>(std::log(min_rate), std::log(max_rate))(r));
      const int ctl = static_cast<int>(i % kControllers);
      const int var = static_cast<int>((i / kControllers) % kVariants);
      try {
        run_stream(F, ctl, var, rate, r(), length, local[ctl]);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lk(m);
        error = std::string(kControllerNames[ctl]) + " at " + std::to_string(rate) + " Hz: " + e.what();
        failed = true;
        break;
      }
    }
    std::lock_guard<std::mutex> lk(m);
    for (int c = 0; c < kControllers; ++c) {
      cells[c].k.add(local[c].k);
      if (local[c].first.seen && !cells[c].first.seen) {
        cells[c].first = local[c].first;
        cells[c].first_rate = local[c].first_rate;
        cells[c].first_variant = local[c].first_variant;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  fs::remove_all(tmp);
  if (failed) {
    std::fprintf(stderr, "tandem_adversarial: %s\n", error.c_str());
    return 2;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;

  adversarial::Counts total;
  std::printf("%-16s %12s %10s %8s %8s %8s %12s %10s | %9s %10s %10s %9s %10s %10s %11s\n", "controller", "samples",
              "rate viol", "onset", "limit", "nonfin", "max excess", "max step", "estops", "late", "latches",
              "lat>10Nm", "active", "faulted", "fallback");
  for (int c = 0; c < kControllers; ++c) {
    const adversarial::Counts& k = cells[c].k;
    total.add(k);
    std::printf("%-16s %12llu %10llu %8llu %8llu %8llu %10.3f Nm %7.3f Nm | %9llu %10llu %10llu %9llu %10llu %10llu %11llu\n",
                kControllerNames[c], static_cast<unsigned long long>(k.samples),
                static_cast<unsigned long long>(k.rate_violations), static_cast<unsigned long long>(k.onset_violations),
                static_cast<unsigned long long>(k.limit_violations), static_cast<unsigned long long>(k.non_finite),
                k.max_step_excess, k.max_step, static_cast<unsigned long long>(k.estop_onsets),
                static_cast<unsigned long long>(k.late_samples), static_cast<unsigned long long>(k.latches),
                static_cast<unsigned long long>(k.latches_above_10nm), static_cast<unsigned long long>(k.active_steps),
                static_cast<unsigned long long>(k.faulted_steps),
                static_cast<unsigned long long>(k.fallbacks));
  }
  for (int c = 0; c < kControllers; ++c) {
    const adversarial::Violation& v = cells[c].first;
    if (!v.seen) continue;
    std::printf("first violation, %s (%s, %.1f Hz): step %llu, torque %.6g -> %.6g N m (allowance %.6g), t %.9g after "
                "%.9g, faults 0x%x, mode %d -> %d%s\n",
                kControllerNames[c], kVariantNames[cells[c].first_variant], cells[c].first_rate,
                static_cast<unsigned long long>(v.step), v.prev, v.torque, v.allowance, v.t, v.t_prev, v.faults,
                v.mode_before, v.mode_after, v.estop_onset ? " (estop onset)" : "");
  }
  std::printf("violating steps: %llu of %llu samples (rate %llu, estop onset %llu, limit %llu, non-finite %llu); "
              "%.1f s wall, %.1f s CPU (%.0f ns CPU per sample)\n",
              static_cast<unsigned long long>(total.violations()), static_cast<unsigned long long>(total.samples),
              static_cast<unsigned long long>(total.rate_violations), static_cast<unsigned long long>(total.onset_violations),
              static_cast<unsigned long long>(total.limit_violations), static_cast<unsigned long long>(total.non_finite),
              secs, cpu, 1e9 * cpu / double(total.samples));
  return total.violations() == 0 ? 0 : 1;
}
