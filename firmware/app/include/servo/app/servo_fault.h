/* SPDX-License-Identifier: MIT */
/**
 * @file servo_fault.h
 * @brief Fault bits: latched until CLEAR_FAULTS, each disables the amplifier, all reported in
 *        the heartbeat (so "no error" can never hide a dead sub-system). Append, never renumber.
 */
#ifndef SERVO_APP_SERVO_FAULT_H
#define SERVO_APP_SERVO_FAULT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SERVO_FAULT_FOLLOWING 0x0001u  /**< |e| above follow_err_max_mm for follow_err_time_s */
#define SERVO_FAULT_ENCODER 0x0002u    /**< encoder status bad, or a jump faster than the axis can move */
#define SERVO_FAULT_SOFT_LIMIT 0x0004u /**< position outside [pos_min_mm, pos_max_mm] while enabled */
#define SERVO_FAULT_HOST_LOST 0x0008u  /**< no valid host command for host_timeout_s: stopped, then disabled */
#define SERVO_FAULT_NOT_FINITE 0x0010u /**< NaN or Inf in the law */
#define SERVO_FAULT_OVERRUN 0x0020u    /**< control interrupt overrun */
#define SERVO_FAULT_AMPLIFIER 0x0040u  /**< amplifier fault input */
#define SERVO_FAULT_PARAM_CRC 0x0080u  /**< parameter block corrupt at boot: defaults loaded */
#define SERVO_FAULT_ESTOP 0x0100u      /**< ESTOP command */
#define SERVO_FAULT_STALL 0x0200u      /**< feedback lost: the count stood while the model said the axis moved */

/** Stable lower-case name of one fault bit ("following", ...), "?" for others. Any context. */
const char *servo_fault_name(uint16_t bit);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_SERVO_FAULT_H */
