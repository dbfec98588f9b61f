/* SPDX-License-Identifier: MIT */
/**
 * @file mps2.h
 * @brief The few registers of QEMU's mps2-an386 (Cortex-M4 with FPU, ARM's AN386 FPGA image
 *        for the MPS2 board) this board uses: SysTick, SCB, and the CMSDK APB UART0. Memory:
 *        4 MB ZBT SSRAM1 at 0x00000000 (code, vector table), 4 MB SSRAM2/3 at 0x20000000 (data).
 */
#ifndef BOARD_QEMU_MPS2_H
#define BOARD_QEMU_MPS2_H

#include <stdint.h>

#define MPS2_REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/* System clock of the AN385/AN386 FPGA images: 25 MHz (SysTick with CLKSOURCE = processor). */
#define MPS2_SYSCLK_HZ 25000000u

/* SysTick (ARMv7-M ARM, B3.3) */
#define SYST_CSR MPS2_REG32(0xE000E010u)
#define SYST_RVR MPS2_REG32(0xE000E014u)
#define SYST_CVR MPS2_REG32(0xE000E018u)
#define SYST_CSR_ENABLE 0x1u
#define SYST_CSR_TICKINT 0x2u
#define SYST_CSR_CLKSOURCE 0x4u

/* System control block */
#define SCB_ICSR MPS2_REG32(0xE000ED04u)
#define SCB_ICSR_PENDSTSET (1u << 26)
#define SCB_ICSR_PENDSTCLR (1u << 25)
#define SCB_CPACR MPS2_REG32(0xE000ED88u)

/* CMSDK APB UART0 (ARM DDI 0479, 4.3) */
#define UART0_BASE 0x40004000u
#define UART0_DATA MPS2_REG32(UART0_BASE + 0x000u)
#define UART0_STATE MPS2_REG32(UART0_BASE + 0x004u)
#define UART0_CTRL MPS2_REG32(UART0_BASE + 0x008u)
#define UART0_BAUDDIV MPS2_REG32(UART0_BASE + 0x010u)
#define UART_STATE_TXFULL 0x1u
#define UART_CTRL_TXEN 0x1u

#endif /* BOARD_QEMU_MPS2_H */
