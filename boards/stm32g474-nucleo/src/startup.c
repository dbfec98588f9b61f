/* SPDX-License-Identifier: MIT */
/*
 * Reset and the vector table (RM0440 12.3, table 97: 16 system exceptions + 102 interrupts).
 * Reset_Handler: FPU on (CPACR CP10/CP11, before any float instruction), .data copied from
 * flash, .bss zeroed, VTOR set, main(). Every other vector lands in Default_Handler, which
 * stops with interrupts off and lets the IWDG reset the part.
 */
#include <stdint.h>

#include "board_g474/board.h"
#include "board_g474/g474_regs.h"

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _estack[];
int main(void);
void Reset_Handler(void);
void Default_Handler(void);

void Default_Handler(void)
{
    G4_ASM("cpsid i");
    for (;;) {
    }
}

void Reset_Handler(void)
{
    G4_REG(SCB_CPACR) |= UINT32_C(0xF) << 20;
    G4_ASM("dsb\n\tisb");
    for (uint32_t *s = _sidata, *d = _sdata; d < _edata; ++s, ++d) {
        *d = *s;
    }
    for (uint32_t *d = _sbss; d < _ebss; ++d) {
        *d = 0u;
    }
    G4_REG(SCB_VTOR) = FLASH_MEM_BASE;
    (void)main();
    for (;;) {
    }
}

typedef void (*vector_t)(void);
#define VECTORS (16u + IRQ_COUNT)

__attribute__((section(".isr_vector"), used)) static const vector_t k_vectors[] = {
    (vector_t)(uintptr_t)_estack,
    Reset_Handler,
    Default_Handler,  /* NMI (also the flash ECC double error) */
    Default_Handler,  /* HardFault */
    Default_Handler,  /* MemManage */
    Default_Handler,  /* BusFault */
    Default_Handler,  /* UsageFault */
    0, 0, 0, 0,       /* reserved */
    Default_Handler, /* SVCall */
    Default_Handler, /* DebugMonitor */
    0,               /* reserved */
    Default_Handler, /* PendSV */
    Default_Handler, /* SysTick */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 0..3 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 4..7 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 8..11 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 12..15 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 16..19 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 20..23 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 24..27 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 28..31 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 32..35 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 36..39 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 40..43 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 44..47 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 48..51 */
    Default_Handler, Default_Handler, TIM6_DAC_IRQHandler, Default_Handler, /* IRQ 52..55 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 56..59 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 60..63 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 64..67 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 68..71 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 72..75 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 76..79 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 80..83 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 84..87 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 88..91 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 92..95 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, /* IRQ 96..99 */
    Default_Handler, Default_Handler, /* IRQ 100..101 */
};
_Static_assert(sizeof k_vectors / sizeof k_vectors[0] == VECTORS, "one vector per exception and IRQ");
