// Cortex-M4F image (QEMU netduinoplus2): runs the generated controller table over the recorded stream
// and prints the outputs over semihosting (newlib rdimon: stdout goes to QEMU's console).
//
// Timer: SysTick on the processor clock (168 MHz on the STM32F407/F405), extended to 32 bits by its
// wrap interrupt. Under `qemu-system-arm -icount shift=K` the emulated processor advances the virtual
// clock by exactly 2^K ns per instruction, so ticks / (168e6 * 2^K * 1e-9) = instructions executed
// (docs/firmware.md). Without -icount the ticks follow the host's wall clock and mean nothing.
// Stack: painted before each measured phase, so the report gives the peak stack of configure() and
// of step() (below the run loop's frame, plus kStackGuard bytes of the caller's own that are not seen).
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "run.hpp"

namespace {

volatile std::uint32_t* const kSystCsr = reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
volatile std::uint32_t* const kSystRvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E014u);
volatile std::uint32_t* const kSystCvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);
volatile std::uint32_t* const kScbIcsr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED04u);
constexpr std::uint32_t kIcsrPendStSet = 1u << 26;
constexpr std::uint32_t kSysTickMask = 0xFFFFFFu;
volatile std::uint32_t g_wraps = 0;

void systick_start() {
  *kSystRvr = kSysTickMask;
  *kSystCvr = 0;
  *kSystCsr = (1u << 2) | (1u << 1) | (1u << 0);  // processor clock, wrap interrupt, enable
}

std::uint64_t timer_now() {
  std::uint32_t w, v, pending;
  do {
    w = g_wraps;
    v = *kSystCvr;
    pending = *kScbIcsr & kIcsrPendStSet;
  } while (w != g_wraps);  // the wrap interrupt ran between the reads: read again
  if (pending != 0 && v > kSysTickMask / 2) ++w;  // reloaded, interrupt not yet taken
  return (std::uint64_t{w} << 24) | (kSysTickMask - v);  // up-counter
}

// Stack high-water mark: the free stack below the caller is painted, the deepest overwritten word
// gives the peak depth. Painted: from kStackGuard bytes below the caller's SP down kStackPaint bytes.
constexpr std::uint32_t kStackPattern = 0xA5A5A5A5u;
constexpr std::uintptr_t kStackGuard = 64, kStackPaint = 12 * 1024;
std::uintptr_t g_paint_top = 0;

__attribute__((noinline)) void stack_paint() {
  std::uintptr_t sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  g_paint_top = sp - kStackGuard;
  for (std::uintptr_t a = g_paint_top - kStackPaint; a < g_paint_top; a += 4)
    *reinterpret_cast<volatile std::uint32_t*>(a) = kStackPattern;
}

std::uint32_t stack_peak() {
  std::uintptr_t a = g_paint_top - kStackPaint;
  while (a < g_paint_top && *reinterpret_cast<volatile std::uint32_t*>(a) == kStackPattern) a += 4;
  return static_cast<std::uint32_t>(g_paint_top - a);  // bytes below the paint top ever written
}

void write_line(const char* line) {
  std::fputs(line, stdout);
  std::fputc('\n', stdout);
}

volatile std::uint32_t g_mallocs = 0;
std::uint32_t heap_allocations() { return g_mallocs; }

}  // namespace

// Linked with -Wl,--wrap=malloc: every malloc() call of the core (and of Eigen inside it) is counted.
extern "C" void* __real_malloc(std::size_t n);
extern "C" void* __wrap_malloc(std::size_t n) {
  g_mallocs = g_mallocs + 1u;
  return __real_malloc(n);
}

extern "C" void SysTick_Handler() { g_wraps = g_wraps + 1u; }

int main() {
  static char buf[2048];
  std::setvbuf(stdout, buf, _IOFBF, sizeof buf);  // fewer semihosting calls
  systick_start();
  {
    // Calibration of the instruction count: 1000 NOPs between two timer reads, and the two reads alone.
    // The report checks that (ticks - overhead) converts back to 1000 instructions.
    const std::uint64_t a = timer_now();
    const std::uint64_t b = timer_now();
    const std::uint64_t c = timer_now();
    __asm__ volatile(".rept 1000\n\tnop\n\t.endr" ::: "memory");
    const std::uint64_t d = timer_now();
    std::printf("K nops=1000 ticks=%lu overhead=%lu\n", static_cast<unsigned long>(d - c),
                static_cast<unsigned long>(b - a));  // (32 bits: newlib-nano's printf has no %llu)
  }
  const tandem::fw::Platform pf{&write_line, &timer_now, &stack_paint, &stack_peak, &heap_allocations};
  const int rc = tandem::fw::run_all(pf);
  std::fflush(stdout);
  return rc;  // newlib exit -> semihosting SYS_EXIT: QEMU's exit status
}
