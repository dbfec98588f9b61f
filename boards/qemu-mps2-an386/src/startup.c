/* SPDX-License-Identifier: MIT */
/* Vector table and reset for mps2-an386: copy .data, zero .bss, enable the FPU (CPACR CP10 and
 * CP11 full access), call main. Faults end the emulation with PIL_EXIT_FAULT. */
#include <stdint.h>

#include "board_qemu/mps2.h"
#include "board_qemu/qemu_board.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void Reset_Handler(void);
void Fault_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void);

void Reset_Handler(void)
{
    const uint32_t *src = &_sidata;
    for (uint32_t *dst = &_sdata; dst < &_edata; ++dst) {
        *dst = *src++;
    }
    for (uint32_t *dst = &_sbss; dst < &_ebss; ++dst) {
        *dst = 0u;
    }
    SCB_CPACR |= (0xFu << 20);
    __asm__ __volatile__("dsb\n\tisb" ::: "memory");
    qemu_board_exit(main());
}

void Fault_Handler(void)
{
    static const char k_msg[] = "pil: processor fault\n";
    qemu_board_uart_write(k_msg, (int32_t)(sizeof k_msg - 1u));
    qemu_board_exit(PIL_EXIT_FAULT);
}

void Default_Handler(void)
{
    Fault_Handler();
}

typedef void (*vector_t)(void);

/* ARMv7-M: initial SP, reset, NMI, HardFault, MemManage, BusFault, UsageFault, 4 reserved,
 * SVCall, DebugMonitor, reserved, PendSV, SysTick. No external interrupt is used. */
__attribute__((section(".isr_vector"), used)) static const vector_t k_vectors[16] = {
    (vector_t)(uintptr_t)&_estack,
    Reset_Handler,
    Default_Handler,
    Fault_Handler,
    Fault_Handler,
    Fault_Handler,
    Fault_Handler,
    0,
    0,
    0,
    0,
    Default_Handler,
    Default_Handler,
    0,
    Default_Handler,
    SysTick_Handler,
};
