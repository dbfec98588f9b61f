/* SPDX-License-Identifier: MIT */
/**
 * @file host_hal.h
 * @brief The host board: every hal_*.h function implemented against a simulated plant.
 *
 * Time advances only through host_hal_step_plant: one control tick applies the last command
 * (zero while the amplifier is disabled) and the disturbance w[k] to the plant. The encoder
 * quantises the plant's measured position to counts. CAN is two in-memory queues; the
 * acceptance filter applies to frames injected with host_hal_can_inject. Faults are injected
 * with the host_hal_set_* functions. Host only (double arithmetic is fine here).
 */
#ifndef BOARD_HOST_HOST_HAL_H
#define BOARD_HOST_HOST_HAL_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
#include "sim/plant.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Disturbance w[k] applied with the command at tick k (model units). */
typedef double (*host_hal_dist_fn)(int32_t k, void *ctx);

/**
 * Bind to plant (reset at y0_mm), encoder resolution mm_per_count, nominal timer rate; clears
 * queues, injected faults and the tick counter. The NVM survives (erase it explicitly).
 */
void host_hal_reset(plant_t *plant, double y0_mm, double mm_per_count, int32_t nominal_rate_hz);

/** Erase the NVM (reads 0xFFFF). */
void host_hal_nvm_erase(void);

/** Flip bits of one NVM word (corruption). */
void host_hal_nvm_corrupt(int32_t word, uint16_t xor_mask);

/** Disturbance source (NULL = none). */
void host_hal_set_disturbance(host_hal_dist_fn fn, void *ctx);

/** Advance the plant one tick with the present command and enable. */
void host_hal_step_plant(void);

/** Ticks stepped since reset; simulated time = ticks / rate. */
int32_t host_hal_ticks(void);

/** Rate of the firmware's last hal_timer_start (0 before). */
int32_t host_hal_rate_hz(void);

/** True between the firmware's hal_timer_start and hal_timer_stop. */
bool host_hal_timer_running(void);

/** Last command written, enable output, number of set_command calls with a non-finite value. */
float host_hal_command_v(void);
bool host_hal_enabled(void);
int32_t host_hal_nonfinite_commands(void);

/** True plant position (mm). */
double host_hal_position_mm(void);

/** Receive side of the drive: false when the queue is full or the filter rejects id. */
bool host_hal_can_inject(const hal_can_frame_t *frame);

/** Take the oldest frame the drive sent; false when none. */
bool host_hal_can_take(hal_can_frame_t *frame);

/** Injected conditions. */
void host_hal_set_encoder_error(bool on);
void host_hal_add_encoder_offset(int32_t counts);
void host_hal_set_amp_fault(bool on);
void host_hal_set_overrun(void);
void host_hal_set_bus_off(bool on);

/*
 * Fault-injection additions (tests/fault). host_hal_reset clears every one of them; none changes
 * what the functions above do while it is off.
 */

/** Encoder stuck: while on, hal_encoder_read returns the count it returned last (status OK). */
void host_hal_set_encoder_hold(bool on);

/**
 * Preset the raw counter so that the next read returns raw_counts (the plant's own count plus
 * the offsets is shifted modulo 2^32, as a 32-bit hardware counter wraps). The sum is computed
 * in uint32_t: a counter walked across 0x7FFFFFFF wraps to -2^31 without undefined behaviour.
 */
void host_hal_encoder_preset(int32_t raw_counts);

/** Amplifier output limit: the plant gets the command clamped to +-volts (volts <= 0: off). */
void host_hal_set_output_limit(double volts);

/**
 * NVM power cut: the next hal_nvm_write erases its n words (0xFFFF, as flash does), programs
 * the first `words` of them in order, then the power is lost: it returns false, and every later
 * write changes nothing and returns false, until host_hal_nvm_power_restore. -1 = never.
 */
void host_hal_nvm_cut_after(int32_t words);
void host_hal_nvm_power_restore(void);
/** True after a cut took effect (until host_hal_nvm_power_restore). */
bool host_hal_nvm_power_lost(void);

/** Read NVM word (0xFFFF out of range), for checks. */
uint16_t host_hal_nvm_word(int32_t word);

/** Frames host_hal_can_inject refused (filter or full queue) since reset. */
int32_t host_hal_can_rejected(void);

#ifdef __cplusplus
}
#endif

#endif /* BOARD_HOST_HOST_HAL_H */
