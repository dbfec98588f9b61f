/* SPDX-License-Identifier: MIT */
/**
 * @file excite.h
 * @brief The identification excitation (issue 18, part 3): a PRBS dither added to the command of
 *        the drive's HOLD loop (closed-loop identification: a linear motor drifts in open loop;
 *        the loop that holds it is the drive's own, fully known), bounded in amplitude and in a
 *        travel window around the start point, ending by itself or aborting with a reason.
 *
 * The dither: a 9-bit maximum-length PRBS (x^9 + x^5 + 1, period 511 bits), each bit held
 * bit_ticks ticks, +-amp_v. Its spectrum is flat to about 0.44 / (bit_ticks Ts): with the default
 * 20 ms bits that is 22 Hz at any rate, the band the sliding surface lives in. The same generator
 * as the host's `servo_sim identify` (host_sim/sim/src/identify.c, its default seed 7), so a host fit of a
 * capture and of a simulated run see the same excitation.
 *
 * It ends (excite_end_t) on the first of, checked every tick in this order:
 *   - the position outside [start - window_mm, start + window_mm] (EXCITE_END_WINDOW),
 *   - |following error| of the HOLD loop above fe_max_mm (EXCITE_END_FOLLOWING),
 *   - the applied command saturated for more than sat_ticks_max ticks in a row
 *     (EXCITE_END_SATURATION: a saturated command is not the command the model sees),
 *   - excite_abort by the drive (host loss, a fault, a mode command: EXCITE_END_ABORTED),
 *   - bits x bit_ticks ticks done (EXCITE_END_DONE: the only success).
 * After any end the dither is 0 from the next tick on; the HOLD loop goes on holding.
 *
 * Contexts: excite_check (any context, pure) validates a configuration; the rest runs in the
 * control interrupt, which owns excite_t (the background asks through the drive's command
 * mailbox, reads the outcome in the status it publishes). Bounded: no loop, no division.
 */
#ifndef SERVO_APP_EXCITE_H
#define SERVO_APP_EXCITE_H

#include <stdint.h>

#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** PRBS period in bits (9-bit LFSR). */
#define EXCITE_PRBS_PERIOD 511
/** Largest run: 16 PRBS periods (a fit wants one or two; the bound keeps the tick counter in
 *  int32_t at any bit_ticks <= EXCITE_BIT_TICKS_MAX). */
#define EXCITE_BITS_MAX (16 * EXCITE_PRBS_PERIOD)
#define EXCITE_BIT_TICKS_MAX 100000

/** What the drive asks for. */
typedef struct {
    float amp_v;          /**< dither amplitude, (0, cmd_limit_v]: checked by the drive */
    int32_t bit_ticks;    /**< ticks per PRBS bit, 1..EXCITE_BIT_TICKS_MAX */
    int32_t bits;         /**< run length in bits, 1..EXCITE_BITS_MAX */
    float window_mm;      /**< half-width of the travel window around the start, > 0 */
    float fe_max_mm;      /**< largest |following error| of the HOLD loop, > 0 */
    int32_t sat_ticks_max;/**< saturated ticks in a row tolerated, >= 0 */
} excite_cfg_t;

/** How a run ended (EXCITE_RUNNING while it runs, EXCITE_IDLE before the first). */
typedef enum {
    EXCITE_IDLE = 0,
    EXCITE_RUNNING = 1,
    EXCITE_END_DONE = 2,
    EXCITE_END_WINDOW = 3,
    EXCITE_END_FOLLOWING = 4,
    EXCITE_END_SATURATION = 5,
    EXCITE_END_ABORTED = 6
} excite_end_t;

/** The run (owned by the control interrupt). */
typedef struct {
    excite_cfg_t cfg;
    int32_t state;        /**< excite_end_t */
    float start_mm;       /**< position at the start */
    uint32_t lfsr;        /**< 9-bit PRBS state, never 0 */
    int32_t tick_in_bit;  /**< 0..bit_ticks - 1 */
    int32_t bits_done;
    int32_t sat_run;      /**< saturated ticks in a row */
    float dither_v;       /**< the dither of the present bit (+-amp_v), 0 when not running */
} excite_t;

/** Defaults: 1 V, 20 ms bits at rate_hz (at least 1 tick), 2 PRBS periods (20.4 s), window
 *  +-5 mm, following error 2 mm, 5 saturated ticks. Any context. */
void excite_cfg_default(excite_cfg_t *cfg, int32_t rate_hz);

/** SERVO_OK, or why cfg cannot run (SERVO_E_NOT_FINITE, SERVO_E_RANGE). Any context, pure. */
servo_err_t excite_check(const excite_cfg_t *cfg);

/** Start a run at position start_mm (interrupt). SERVO_OK, or the reason and *ex unchanged: the
 *  configuration refused (excite_check), start_mm not finite, a run already running
 *  (SERVO_E_STATE). */
servo_err_t excite_start(excite_t *ex, const excite_cfg_t *cfg, float start_mm);

/**
 * One control tick while running (interrupt): from this tick's position, the HOLD loop's following
 * error and whether the previous tick's applied command was saturated, either the dither to add
 * to this tick's command (the run goes on) or 0 and the end (the state says which). Not running:
 * returns 0.
 */
float excite_step(excite_t *ex, float pos_mm, float following_mm, int32_t saturated);

/** End a running run (interrupt: host loss, a fault, a mode command). No effect otherwise. */
void excite_abort(excite_t *ex);

/** Ticks of a whole run of cfg (bits x bit_ticks). Any context. */
int32_t excite_run_ticks(const excite_cfg_t *cfg);

/** Short name of an end ("idle", "running", "done", "window", "following", "saturation", "aborted"). */
const char *excite_end_name(int32_t end);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_EXCITE_H */
