// The firmware's run loop, shared by the Cortex-M4F image (main_target.cpp) and the host reference
// program (host/fwref_main.cpp): every controller of the table over the whole recorded stream.
//
// Output protocol (one line each, parsed by the comparison in host/fwref_main.cpp):
//   K nops=1000 ticks=<t> overhead=<t>   (target only, before begin: instruction-count calibration)
//   TANDEM-FW begin controllers=<n> samples=<N>
//   C <i> <name> configure=<ok|error message> ticks=<configure timer ticks> stack=<bytes> allocs=<n>
//   T <i> steps=<N> min=<ticks> max=<ticks> sum=<ticks> overhead=<ticks> stack=<bytes> allocs=<n>
//       a silent pass over the stream (no printing): timer ticks per step() and the peak stack
//       depth of step() below the caller; allocs = malloc calls during configure() / all step()s
//   S <i> <seq> <faults hex> <torque> <ref_angle> <ref_velocity> <raw_angle> <raw_velocity>
//       the printing pass (after reset() and the entry's start()); floats as the 8 hex digits of their IEEE-754 bits
//   TANDEM-FW end status=<0|1>
#pragma once

#include <cstdint>

#include "fw_table.hpp"

namespace tandem::fw {

/// The controller's sensor sample for one recorded record (the knee stands in for the motor encoder).
template <typename S>
Sample<S> to_sample(const InputRecord& r, S ratio) {
  Sample<S> s;
  s.t = S(r.t);
  s.seq = r.seq;
  for (int i = 0; i < 2; ++i) {
    s.human_angle[i] = S(r.human_angle[i]);
    s.human_velocity[i] = S(r.human_velocity[i]);
  }
  s.thigh_angle = S(r.thigh_angle);
  s.load_fz = S(r.load_fz);
  s.motor_angle = S(r.knee_angle) * ratio;
  s.motor_velocity = S(r.knee_velocity) * ratio;
  return s;
}

struct Platform {
  void (*write_line)(const char* line);  ///< prints one line (without the newline)
  std::uint64_t (*timer_now)();          ///< a free-running tick counter (0 where there is none)
  void (*stack_paint)();                 ///< fills the free stack below the caller with a pattern
  std::uint32_t (*stack_peak)();         ///< bytes of it used since the paint (0 where unmeasured)
  std::uint32_t (*heap_allocations)();   ///< malloc calls so far (the target wraps malloc; host: 0)
};

/// Runs the whole table; returns 0 when every controller configured.
int run_all(const Platform& platform);

}  // namespace tandem::fw
