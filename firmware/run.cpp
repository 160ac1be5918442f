#include "run.hpp"

#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "fw_table.hpp"

namespace tandem::fw {
namespace {

// Decimal text of a 64-bit count (newlib-nano's printf has no %llu).
struct U64 {
  char s[21];
  explicit U64(std::uint64_t v) {
    char tmp[21];
    int n = 0;
    do {
      tmp[n++] = static_cast<char>('0' + v % 10u);
      v /= 10u;
    } while (v != 0 && n < 20);
    for (int i = 0; i < n; ++i) s[i] = tmp[n - 1 - i];
    s[n] = '\0';
  }
};

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

}  // namespace

int run_all(const Platform& pf) {
  char line[160];
  int status = 0;
  std::snprintf(line, sizeof line, "TANDEM-FW begin controllers=%u samples=%u",
                static_cast<unsigned>(kControllerCount), static_cast<unsigned>(kInputCount));
  pf.write_line(line);

  // Cost of reading the timer twice, subtracted from the per-step numbers by the report.
  std::uint64_t overhead = UINT64_MAX;
  for (int k = 0; k < 8; ++k) {
    const std::uint64_t a = pf.timer_now();
    const std::uint64_t b = pf.timer_now();
    if (b - a < overhead) overhead = b - a;
  }

  for (std::size_t i = 0; i < kControllerCount; ++i) {
    const ControllerEntry& e = kControllers[i];
    Status st;
    pf.stack_paint();
    const std::uint32_t a0 = pf.heap_allocations();
    const std::uint64_t c0 = pf.timer_now();
    Controller<float>* c = e.make(st);
    const std::uint64_t c1 = pf.timer_now();
    const std::uint32_t cstack = pf.stack_peak();
    const std::uint32_t callocs = pf.heap_allocations() - a0;
    std::snprintf(line, sizeof line, "C %u %s configure=%s ticks=%s stack=%" PRIu32 " allocs=%" PRIu32,
                  static_cast<unsigned>(i), e.name, c != nullptr ? "ok" : (st.error != nullptr ? st.error : "error"),
                  U64(c1 - c0).s, cstack, callocs);
    pf.write_line(line);
    if (c == nullptr) {
      status = 1;
      continue;
    }
    // Silent pass: time and stack of step() alone.
    c->reset();
    if (e.start != nullptr) e.start(*c);
    std::uint64_t tmin = UINT64_MAX, tmax = 0, tsum = 0;
    pf.stack_paint();
    const std::uint32_t a1 = pf.heap_allocations();
    for (std::size_t n = 0; n < kInputCount; ++n) {
      const Sample<float> s = to_sample(kInputs[n], e.transmission_ratio);
      const std::uint64_t t0 = pf.timer_now();
      const Command<float> cmd = c->step(s);
      const std::uint64_t t1 = pf.timer_now();
      const std::uint64_t dt = t1 - t0;
      if (dt < tmin) tmin = dt;
      if (dt > tmax) tmax = dt;
      tsum += dt;
      if (cmd.faults == 0xFFFFFFFFu) status = 1;  // keeps the call observable; never true
    }
    const std::uint32_t sstack = pf.stack_peak();
    const std::uint32_t sallocs = pf.heap_allocations() - a1;
    std::snprintf(line, sizeof line,
                  "T %u steps=%u min=%s max=%s sum=%s overhead=%s stack=%" PRIu32 " allocs=%" PRIu32,
                  static_cast<unsigned>(i), static_cast<unsigned>(kInputCount), U64(tmin).s, U64(tmax).s, U64(tsum).s,
                  U64(overhead).s, sstack, sallocs);
    pf.write_line(line);
    // Printing pass: the outputs, from the same initial state.
    c->reset();
    if (e.start != nullptr) e.start(*c);
    for (std::size_t n = 0; n < kInputCount; ++n) {
      const Sample<float> s = to_sample(kInputs[n], e.transmission_ratio);
      const Command<float> cmd = c->step(s);
      std::snprintf(line, sizeof line,
                    "S %u %" PRIu32 " %08" PRIx32 " %08" PRIx32 " %08" PRIx32 " %08" PRIx32 " %08" PRIx32
                    " %08" PRIx32,
                    static_cast<unsigned>(i), s.seq, cmd.faults, bits(cmd.torque), bits(cmd.ref_angle),
                    bits(cmd.ref_velocity), bits(cmd.raw_angle), bits(cmd.raw_velocity));
      pf.write_line(line);
    }
  }
  std::snprintf(line, sizeof line, "TANDEM-FW end status=%d", status);
  pf.write_line(line);
  return status;
}

}  // namespace tandem::fw
