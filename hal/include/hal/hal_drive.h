/* SPDX-License-Identifier: MIT */
/**
 * @file hal_drive.h
 * @brief ELMO-style servo amplifier: analog command (volts), enable output, fault input.
 */
#ifndef HAL_DRIVE_H
#define HAL_DRIVE_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Write the analog command in volts (the DAC saturates at the board's range). Interrupt context. */
void hal_drive_set_command(float cmd_v);

/** Drive the amplifier's enable input. Interrupt context. */
void hal_drive_enable(bool on);

/** True while the amplifier's fault output is active. Interrupt context. */
bool hal_drive_fault(void);

#ifdef __cplusplus
}
#endif

#endif /* HAL_DRIVE_H */
