#include "tandem/runtime/loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace tandem::runtime {

std::vector<std::string> apply_realtime(const RtOptions& o, std::vector<std::string>* applied) {
  std::vector<std::string> w;
  auto ok = [&](const std::string& what) {
    if (applied) applied->push_back(what);
  };
  if (o.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
      w.push_back(std::string("mlockall not permitted (") + std::strerror(errno) +
                  "): memory may be paged out; continuing without locked memory");
    else
      ok("mlockall");
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (o.cpu >= CPU_SETSIZE) {
      w.push_back("cpu " + std::to_string(o.cpu) + " out of range; not pinned");
    } else {
      CPU_SET(o.cpu, &set);
      const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
      if (rc != 0)
        w.push_back("cannot pin to cpu " + std::to_string(o.cpu) + " (" + std::strerror(rc) + "); not pinned");
      else
        ok("pinned to cpu " + std::to_string(o.cpu));
    }
  }
  if (o.fifo) {
    sched_param sp{};
    sp.sched_priority = std::clamp(o.priority, sched_get_priority_min(SCHED_FIFO), sched_get_priority_max(SCHED_FIFO));
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc != 0)
      w.push_back(std::string("SCHED_FIFO not permitted (") + std::strerror(rc) +
                  "): running with the normal scheduler; expect larger jitter");
    else
      ok("SCHED_FIFO priority " + std::to_string(sp.sched_priority));
  }
  return w;
}

std::int64_t percentile(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double n = static_cast<double>(v.size());
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * n - 1e-9));
  rank = std::clamp<std::size_t>(rank, 1, v.size());
  return v[rank - 1];
}

TimingStats summarize_timing(const std::vector<std::int64_t>& periods, const std::vector<std::int64_t>& latencies,
                             const std::vector<std::int64_t>& finish, std::int64_t nominal, std::uint64_t missed) {
  TimingStats s;
  s.nominal_ns = nominal;
  s.ticks = finish.size();
  s.periods = periods.size();
  s.missed_deadlines = missed;
  for (std::int64_t f : finish)
    if (f > nominal) ++s.overruns;
  std::vector<std::int64_t> jit(periods.size());
  for (std::size_t i = 0; i < periods.size(); ++i) jit[i] = std::abs(periods[i] - nominal);
  s.jitter_p50_ns = percentile(jit, 50);
  s.jitter_p99_ns = percentile(jit, 99);
  s.jitter_p999_ns = percentile(jit, 99.9);
  s.jitter_max_ns = percentile(jit, 100);
  if (!periods.empty()) {
    s.period_min_ns = *std::min_element(periods.begin(), periods.end());
    s.period_max_ns = *std::max_element(periods.begin(), periods.end());
    long double sum = 0;
    for (std::int64_t p : periods) sum += static_cast<long double>(p);
    s.period_mean_ns = static_cast<double>(sum / static_cast<long double>(periods.size()));
  }
  s.latency_p50_ns = percentile(latencies, 50);
  s.latency_p99_ns = percentile(latencies, 99);
  s.latency_p999_ns = percentile(latencies, 99.9);
  s.latency_max_ns = percentile(latencies, 100);
  s.bin_width_ns = std::max<std::int64_t>(1, nominal / 100);
  s.histogram.assign(201, 0);
  for (std::int64_t p : periods) {
    const std::int64_t b = p < 0 ? 0 : std::min<std::int64_t>(p / s.bin_width_ns, 200);
    ++s.histogram[static_cast<std::size_t>(b)];
  }
  return s;
}

std::string format_timing(const TimingStats& s) {
  char buf[1024];
  const double us = 1e-3;
  std::snprintf(buf, sizeof(buf),
                "timing: %llu ticks at %.1f Hz, period mean %.3f us (min %.3f, max %.3f)\n"
                "  jitter |period - nominal|: p50 %.3f us, p99 %.3f us, p99.9 %.3f us, max %.3f us\n"
                "  wake-up latency:           p50 %.3f us, p99 %.3f us, p99.9 %.3f us, max %.3f us\n"
                "  overruns %llu, missed deadlines %llu\n",
                static_cast<unsigned long long>(s.ticks), s.nominal_ns > 0 ? 1e9 / static_cast<double>(s.nominal_ns) : 0.0,
                s.period_mean_ns * us, static_cast<double>(s.period_min_ns) * us,
                static_cast<double>(s.period_max_ns) * us, static_cast<double>(s.jitter_p50_ns) * us,
                static_cast<double>(s.jitter_p99_ns) * us, static_cast<double>(s.jitter_p999_ns) * us,
                static_cast<double>(s.jitter_max_ns) * us, static_cast<double>(s.latency_p50_ns) * us,
                static_cast<double>(s.latency_p99_ns) * us, static_cast<double>(s.latency_p999_ns) * us,
                static_cast<double>(s.latency_max_ns) * us, static_cast<unsigned long long>(s.overruns),
                static_cast<unsigned long long>(s.missed_deadlines));
  std::string out = buf;
  out += "  period histogram (bin start us: count):";
  int shown = 0;
  for (std::size_t b = 0; b < s.histogram.size(); ++b) {
    if (s.histogram[b] == 0) continue;
    std::snprintf(buf, sizeof(buf), "%s %.0f%s: %llu", shown % 8 == 0 ? "\n   " : "",
                  static_cast<double>(static_cast<std::int64_t>(b) * s.bin_width_ns) * us,
                  b + 1 == s.histogram.size() ? "+" : "", static_cast<unsigned long long>(s.histogram[b]));
    out += buf;
    ++shown;
  }
  out += "\n";
  return out;
}

Loop::Loop(const LoopConfig& cfg) : cfg_(cfg) {
  if (!(std::isfinite(cfg.rate_hz) && cfg.rate_hz > 0 && cfg.rate_hz <= 1e6))
    throw std::invalid_argument("loop: rate must be a finite value in (0, 1e6] Hz, got " + std::to_string(cfg.rate_hz));
  if (!(std::isfinite(cfg.duration_s) && cfg.duration_s >= 0))
    throw std::invalid_argument("loop: duration must be a finite value >= 0 s, got " + std::to_string(cfg.duration_s));
  const double ticks = std::round(cfg.duration_s * cfg.rate_hz);
  if (ticks > 4294967296.0) throw std::invalid_argument("loop: more than 2^32 ticks");
  ticks_ = static_cast<std::uint64_t>(ticks);
  period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / cfg.rate_hz));
}

void Loop::add_task(const std::string& name, int divider, Task fn, int phase) {
  if (divider < 1) throw std::invalid_argument("loop: task '" + name + "': divider must be >= 1");
  if (phase < 0 || phase >= divider) throw std::invalid_argument("loop: task '" + name + "': phase must be in [0, divider)");
  if (!fn) throw std::invalid_argument("loop: task '" + name + "': empty function");
  tasks_.push_back({name, divider, phase, std::move(fn)});
}

bool Loop::run_tasks(const Tick& tk, std::vector<std::uint64_t>& calls) {
  bool go = true;
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const Entry& e = tasks_[i];
    if (tk.index % static_cast<std::uint64_t>(e.divider) != static_cast<std::uint64_t>(e.phase)) continue;
    ++calls[i];
    if (!e.fn(tk)) go = false;
  }
  return go;
}

namespace {
std::int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}
void sleep_until(std::int64_t t) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(t / 1000000000LL);
  ts.tv_nsec = static_cast<long>(t % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}
}  // namespace

LoopResult Loop::run() {
  LoopResult res;
  res.task_calls.assign(tasks_.size(), 0);
  stop_.store(false);
  // every buffer is allocated here, before the first tick
  std::vector<std::int64_t> periods, latencies, finish;
  periods.reserve(ticks_);
  latencies.reserve(ticks_);
  finish.reserve(ticks_);
  const double rate = cfg_.rate_hz;
  std::uint64_t missed = 0;

  if (cfg_.virtual_clock) {
    Tick tk;
    for (std::uint64_t k = 0; k < ticks_ && !stop_.load(std::memory_order_relaxed); ++k) {
      tk.index = k;
      tk.t = static_cast<double>(k) / rate;
      if (k > 0) periods.push_back(period_ns_);
      latencies.push_back(0);
      finish.push_back(0);
      if (!run_tasks(tk, res.task_calls)) {
        res.stopped_by_task = true;
        break;
      }
    }
  } else {
    // the calling thread gets its scheduling, affinity and memory locking back after the run
    int old_policy = SCHED_OTHER;
    sched_param old_param{};
    const bool have_sched = pthread_getschedparam(pthread_self(), &old_policy, &old_param) == 0;
    cpu_set_t old_set;
    CPU_ZERO(&old_set);
    const bool have_affinity = pthread_getaffinity_np(pthread_self(), sizeof(old_set), &old_set) == 0;
    if (cfg_.realtime) res.warnings = apply_realtime(cfg_.rt, &res.applied);
    struct Restore {
      bool sched, affinity, unlock;
      int policy;
      sched_param param;
      cpu_set_t set;
      ~Restore() {
        if (sched) pthread_setschedparam(pthread_self(), policy, &param);
        if (affinity) pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
        if (unlock) munlockall();
      }
    } restore{have_sched && cfg_.realtime, have_affinity && cfg_.realtime && cfg_.rt.cpu >= 0,
              cfg_.realtime && cfg_.rt.lock_memory, old_policy, old_param, old_set};
    const std::int64_t start = now_ns() + period_ns_;  // first deadline one period ahead
    std::uint64_t k = 0;
    std::int64_t prev_wake = 0, prev_finish = 0;
    while (k < ticks_ && !stop_.load(std::memory_order_relaxed)) {
      const std::int64_t deadline = start + static_cast<std::int64_t>(k) * period_ns_;
      sleep_until(deadline);
      const std::int64_t wake = now_ns();
      Tick tk;
      tk.index = k;
      tk.t = static_cast<double>(k) / rate;
      tk.latency_ns = wake - deadline;
      tk.prev_finish_ns = prev_finish;
      if (!latencies.empty()) periods.push_back(wake - prev_wake);
      latencies.push_back(tk.latency_ns);
      const bool go = run_tasks(tk, res.task_calls);
      const std::int64_t end = now_ns();
      prev_finish = end - deadline;
      finish.push_back(prev_finish);
      prev_wake = wake;
      if (!go) {
        res.stopped_by_task = true;
        break;
      }
      // next deadline; skip the ones already passed entirely
      std::uint64_t next = k + 1;
      const std::int64_t next_deadline = start + static_cast<std::int64_t>(next) * period_ns_;
      if (end > next_deadline + period_ns_) {
        // only deadlines within the run count as missed (not the ones after its last tick)
        const auto skip = std::min(static_cast<std::uint64_t>((end - next_deadline) / period_ns_),
                                   next < ticks_ ? ticks_ - next : std::uint64_t{0});
        missed += skip;
        next += skip;
      }
      k = next;
    }
  }
  res.timing = summarize_timing(periods, latencies, finish, period_ns_, missed);
  return res;
}

}  // namespace tandem::runtime
