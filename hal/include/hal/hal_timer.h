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

/** (Re)start the control timer at rate_hz (> 0). Background context, interrupt not running. */
void hal_timer_set_rate_hz(int32_t rate_hz);

/**
 * True when the control interrupt was requested again before the previous one returned
 * (overrun); reading clears the flag. Interrupt context.
 */
bool hal_timer_take_overrun(void);

#ifdef __cplusplus
}
#endif

#endif /* HAL_TIMER_H */
