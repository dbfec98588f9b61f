/* SPDX-License-Identifier: MIT */
/**
 * @file pil_script.h
 * @brief The processor-in-the-loop session, shared by the QEMU image and the host program that
 *        reproduces it (tests/pil/pil_host.c): the command script (frames due at each tick, built
 *        with the firmware's codec), the check of what the drive answered and which states it
 *        reached, and the per-tick trace line (k, state, flags, y, r, u; floats as hex bits).
 *
 * Per control tick k both builds do, in this order: servo_isr, pil_script_trace_line on the
 * published status, the plant step, the frames pil_script_frame yields for k into the drive's
 * receive queue, servo_poll, every frame the drive sent to pil_script_observe_frame.
 */
#ifndef BOARD_QEMU_PIL_SCRIPT_H
#define BOARD_QEMU_PIL_SCRIPT_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
#include "servo/app/servo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Control rate of the session (both plants step at 10 ms). */
#define PIL_RATE_HZ 100
/** Ticks the session runs. */
#define PIL_TICKS 640
/** Encoder resolution (the firmware's default enc_mm_per_count). */
#define PIL_MM_PER_COUNT 0.005
/** Longest trace line including the newline and the terminating NUL. */
#define PIL_TRACE_LINE_MAX 64

/**
 * Before servo_init, for a session on the smrc_pp form (the any-axis law: the paper plant's model
 * with law_form 2): the defaults with law_form 2 saved in the drive's NVM, which servo_init loads
 * and derives, its design step included, before it starts the control timer (a SET_PARAM of
 * law_form would run that step in one background poll, longer than a tick). SERVO_OK, or the
 * save's refusal. Background context, before servo_init.
 */
servo_err_t pil_script_boot_smrc_pp(void);

/** Reset the script and its checks. */
void pil_script_reset(void);

/** The i-th frame due at tick k (i = 0, 1, ...): false when there is none left for k. */
bool pil_script_frame(int32_t k, int32_t i, hal_can_frame_t *out);

/** A frame the drive sent (replies are checked: every command accepted). */
void pil_script_observe_frame(const hal_can_frame_t *f);

/** The status after tick k's servo_isr (states reached, faults). */
void pil_script_observe_status(const servo_status_t *st);

/**
 * 0 when the session reached every state in order (DISABLED, HOLD, POSITIONING, TRACKING with
 * the SMRC engaged, POSITIONING, DISABLED), every command was answered with reason 0 and no fault
 * was latched; otherwise a code naming the first failed check (10 + which).
 */
int32_t pil_script_result(void);

/** "kkkkkkkk s ff yyyyyyyy rrrrrrrr uuuuuuuu\n" (hex, floats as their IEEE-754 bits); returns its length. */
int32_t pil_script_trace_line(char *buf, const servo_status_t *st);

#ifdef __cplusplus
}
#endif

#endif /* BOARD_QEMU_PIL_SCRIPT_H */
