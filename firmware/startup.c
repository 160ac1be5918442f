/* Minimal Cortex-M4F start-up for QEMU's netduinoplus2 (STM32F405): vector table, reset handler that
 * copies .data, enables the FPU and hands over to newlib's _start (rdimon: semihosting, zeroes .bss,
 * runs the C++ constructors, calls main, exits through semihosting). No clock or flash set-up: QEMU
 * needs none; a real board would add its clock tree (168 MHz PLL) and flash wait states here. */
#include <stdint.h>

extern uint32_t _estack;
extern uint32_t _sidata, _sdata, _edata;
extern void _start(void);
void Reset_Handler(void);
void Fault_Handler(void);
void SysTick_Handler(void);

/* Semihosting: print a message and stop QEMU with a non-zero exit status. */
static void semihost_fail(const char* msg) {
  register uintptr_t r0 __asm__("r0") = 0x04u; /* SYS_WRITE0, r1 = string */
  register uintptr_t r1 __asm__("r1") = (uintptr_t)msg;
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  r0 = 0x18u;     /* SYS_EXIT, r1 = reason (AArch32) */
  r1 = 0x20023u;  /* ADP_Stopped_RunTimeErrorUnknown: QEMU exits with status 1 */
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  for (;;) {
  }
}

void Fault_Handler(void) { semihost_fail("TANDEM-FW fault: hard fault / bus fault / usage fault\n"); }

__attribute__((section(".isr_vector"), used)) const uintptr_t g_vectors[16] = {
    (uintptr_t)&_estack,        /* initial main stack pointer */
    (uintptr_t)Reset_Handler, /* reset */
    (uintptr_t)Fault_Handler, /* NMI */
    (uintptr_t)Fault_Handler, /* HardFault */
    (uintptr_t)Fault_Handler, /* MemManage */
    (uintptr_t)Fault_Handler, /* BusFault */
    (uintptr_t)Fault_Handler, /* UsageFault */
    0, 0, 0, 0,                 /* reserved */
    (uintptr_t)Fault_Handler, /* SVCall */
    (uintptr_t)Fault_Handler, /* DebugMonitor */
    0,                          /* reserved */
    (uintptr_t)Fault_Handler, /* PendSV */
    (uintptr_t)SysTick_Handler,
};

void Reset_Handler(void) {
  /* .data: load address in flash -> run address in RAM (newlib's crt0 does not copy it). */
  const uint32_t* src = &_sidata;
  for (uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  /* CPACR: full access to CP10 and CP11 (the FPU) before any floating-point instruction. */
  volatile uint32_t* const cpacr = (volatile uint32_t*)0xE000ED88u;
  *cpacr |= (0xFu << 20);
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  _start();
  semihost_fail("TANDEM-FW fault: _start returned\n");
}
