/* SPDX-License-Identifier: MIT */
/**
 * @file hal_timer.h
 * @brief The control timer that triggers servo_isr at a fixed rate.
 */
#ifndef HAL_TIMER_H
#define HAL_TIMER_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The board's nominal control rate in Hz (what its clock tree was designed for). Any context. */
int32_t hal_timer_nominal_rate_hz(void);

/**
 * Start the control timer at rate_hz (> 0): servo_isr runs from the next period on (it may run
 * at once on return). Called last by servo_init, when everything the interrupt reads is set up,
 * and by the background after hal_timer_stop to change the rate. Background context.
 */
void hal_timer_start(int32_t rate_hz);

/**
 * Stop the control timer: when it returns, servo_isr is not running and will not run until
 * hal_timer_start (a request pending at the call is discarded). Background context.
 */
void hal_timer_stop(void);

/**
 * True when the control interrupt was requested again before the previous one returned
 * (overrun); reading clears the flag. Interrupt context.
 */
bool hal_timer_take_overrun(void);

#ifdef __cplusplus
}
#endif

#endif /* HAL_TIMER_H */
