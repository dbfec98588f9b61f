/* SPDX-License-Identifier: MIT */
/**
 * @file hal_board.h
 * @brief Board services: init, critical sections, a memory barrier, a running clock.
 */
#ifndef HAL_BOARD_H
#define HAL_BOARD_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Clocks, pins and peripherals; called once by servo_init before anything else. */
void hal_board_init(void);

/** Block the control interrupt; returns the previous mask for hal_board_critical_exit. Background context. */
uint32_t hal_board_critical_enter(void);

/** Restore the interrupt mask returned by hal_board_critical_enter. Background context. */
void hal_board_critical_exit(uint32_t saved);

/**
 * Compiler and memory barrier: every store before it is visible before any store after it
 * (DMB on Cortex-M; a compiler barrier on C28x). Used to publish data to the other context
 * before the flag that hands it over. Any context.
 */
void hal_board_barrier(void);

/** Microsecond clock that counts up from boot and wraps. Any context. */
uint32_t hal_board_time_us(void);

#ifdef __cplusplus
}
#endif

#endif /* HAL_BOARD_H */
