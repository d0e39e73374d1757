/* Bare-metal start for the MPS2-AN386 Cortex-M4F under QEMU: vector table, .data/.bss,
 * the FPU on, semihosting for stdio; main's return value is the exit code. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern int main(void);
extern void initialise_monitor_handles(void);
void reset_handler(void);

/* the initial stack pointer and the reset vector, as the core reads them at address 0 */
__attribute__((section(".vectors"), used))
static const uintptr_t vectors[2] = {(uintptr_t)&_estack, (uintptr_t)reset_handler};

void reset_handler(void)
{
  uint32_t *src = &_sidata, *dst = &_sdata;
  while (dst < &_edata) *dst++ = *src++;
  for (dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
  *(volatile uint32_t*)0xE000ED88u |= 0xFu << 20; /* CPACR: CP10, CP11 full access */
  __asm volatile("dsb\n isb");
  initialise_monitor_handles();
  exit(main());
}

void _init(void) {} /* newlib's init/fini hooks (no crti.o without the start files) */
void _fini(void) {}
