/* SPDX-License-Identifier: MIT */
/**
 * @file qemu_board.h
 * @brief The mps2-an386 PIL board's own services: the plant bound to encoder and drive, the
 *        CAN queues the script feeds, the UART trace, semihosting exit, the law bench.
 */
#ifndef BOARD_QEMU_QEMU_BOARD_H
#define BOARD_QEMU_QEMU_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"

/** Exit codes of the image besides pil_script_result's. */
#define PIL_EXIT_MISSED_TICK 3 /**< the background fell a whole tick behind */
#define PIL_EXIT_LATE_POLL 4   /**< a tick interrupted the background's poll */
#define PIL_EXIT_FAULT 5       /**< a processor fault (HardFault, MemManage, BusFault, UsageFault) */
#define PIL_EXIT_LAW_BENCH 6   /**< the law bench was refused a configuration or a step */
#define PIL_EXIT_PLANT 7       /**< the plant's constants were refused */
#define PIL_EXIT_BOOT_PARAMS 8 /**< the smrc_pp image could not save its parameters (PIL_LAW_PP) */

/** Bind the plant (paper, or pmslm when built with PIL_PLANT_PMSLM) at rest at 0 mm, amplifier off. */
void qemu_board_plant_init(void);

/** Advance the plant one tick with the present command and enable. Interrupt context. */
void qemu_board_step_plant(void);

/** Into the drive's receive queue (the acceptance filter applies); false when refused. */
bool qemu_board_can_inject(const hal_can_frame_t *frame);

/** Oldest frame the drive sent; false when none. */
bool qemu_board_can_take(hal_can_frame_t *frame);

/** Control ticks handled since boot (interrupt writes, background reads). */
int32_t qemu_board_ticks(void);

/** UART0 on, 8N1 (QEMU ignores the divider). */
void qemu_board_uart_init(void);

/** Write n bytes to UART0 (polled). */
void qemu_board_uart_write(const char *s, int32_t n);

/** End the emulation with exit status code (semihosting SYS_EXIT_EXTENDED). */
void qemu_board_exit(int32_t code) __attribute__((noreturn));

/** Law (18) alone at lag N: N + 2 warm-up steps, then the measured steps (pil_law_step). 0 or PIL_EXIT_LAW_BENCH. */
int32_t pil_law_bench(void);

#endif /* BOARD_QEMU_QEMU_BOARD_H */
