/* SPDX-License-Identifier: MIT */
/**
 * @file servo.h
 * @brief The drive application: servo_init, the control interrupt servo_isr, and the
 *        background loop servo_poll (CAN, parameters, NVM).
 *
 * States (CiA 402 in brackets): DISABLED (switch on disabled), HOLD, POSITIONING, TRACKING
 * (operation enabled, modes of operation), STOPPING (quick stop active / fault reaction),
 * FAULT. HOLD, POSITIONING and STOPPING run the SMC (16) on a move profile; TRACKING runs the
 * SMRC (18) on offset + A sin(2 pi t / (N Ts)), with the SMC until a period of history exists.
 *
 * Both laws record (y, r, applied u) every enabled tick, so the SMRC engages at once when
 * tracking starts after at least N + 1 enabled ticks. The history is cleared before the
 * amplifier is enabled (while disabled the plant is not driven by u) and when N changes.
 */
#ifndef SERVO_APP_SERVO_H
#define SERVO_APP_SERVO_H

#include <stdbool.h>
#include <stdint.h>

#include "servo/app/params.h"
#include "servo/smrc.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Drive state (the heartbeat's state byte). Part of the protocol. */
typedef enum {
    SERVO_STATE_DISABLED = 0,
    SERVO_STATE_HOLD = 1,
    SERVO_STATE_POSITIONING = 2,
    SERVO_STATE_TRACKING = 3,
    SERVO_STATE_STOPPING = 4,
    SERVO_STATE_FAULT = 5
} servo_state_t;

/** Heartbeat flag bits. */
#define SERVO_FLAG_BAND 0x01u      /**< |s| above Delta_QSM for band_m samples */
#define SERVO_FLAG_SMRC 0x02u      /**< tracking with the repetitive law engaged (lag N) */
#define SERVO_FLAG_MOVE_DONE 0x04u /**< HOLD/POSITIONING reference at rest */
#define SERVO_FLAG_DEFAULTS 0x08u  /**< parameters are the defaults (NVM blank or corrupt) */
#define SERVO_FLAG_BUS_OFF 0x10u   /**< the CAN controller went bus-off since boot */
#define SERVO_FLAG_TRK_READY 0x20u /**< a tracking reference is configured */
#define SERVO_FLAG_WATCHDOG 0x40u  /**< host watchdog armed */
#define SERVO_FLAG_METER 0x80u     /**< the disturbance meter has a result */

/** What the control interrupt publishes each tick (consistent copy via servo_get_status). */
typedef struct {
    uint32_t tick;        /**< control ticks since servo_init */
    uint16_t state;       /**< servo_state_t */
    uint16_t faults;      /**< SERVO_FAULT_* latched */
    uint16_t flags;       /**< SERVO_FLAG_* */
    float pos_mm;         /**< measured y[k] */
    float ref_mm;         /**< r[k] */
    float err_mm;         /**< e[k] = y[k] - r[k] */
    float s_mm;           /**< s[k] of the active law */
    float cmd_v;          /**< command applied this tick */
    float band_mm;        /**< Delta_QSM of the active law and lag */
    int32_t lag;          /**< active lag (1 = SMC, N = SMRC) */
    uint16_t law;         /**< 0 = SMC instance, 1 = tracking instance */
    int32_t trk_history;  /**< samples in the tracking law's ring */
    int32_t trk_n;        /**< N of the tracking law */
    float meter_delta_mm; /**< last measured Delta */
    float meter_mid_mm;   /**< last measured midpoint: the d* that centres d */
    int32_t meter_lag;    /**< lag of that result */
    uint16_t meter_law;   /**< law of that result */
    uint32_t meter_seq;   /**< results so far */
    uint32_t band_events; /**< rising edges of the band flag */
    uint16_t ref_rest;    /**< 1: the reference rests and stays until a command moves it (HOLD,
                               POSITIONING or STOPPING with the profile done) */
    uint16_t on_path;     /**< 1: TRACKING on the periodic path (0 during its approach) */
    uint16_t excite_state;/**< excite_end_t of the excitation (issue 18): idle, running, how it ended */
} servo_status_t;

/** Boot: board, parameters from NVM (defaults + PARAM_CRC fault if corrupt), timer, CAN filter. */
void servo_init(void);

/** The control interrupt: sense, check, reference, law, clamp, command, record. Interrupt context. */
void servo_isr(void);

/** The background loop: CAN receive/decode/answer, parameters, NVM, cyclic frames. Background context. */
void servo_poll(void);

/** A consistent copy of the interrupt's latest status (if every read overlapped a write, the last
 *  consistent one: never a torn copy). Background context. */
void servo_get_status(servo_status_t *out);

/** The parameters as the background holds them (the interrupt gets them at its next safe point). */
const servo_params_t *servo_get_params(void);

/** The reaching-law gains and d* the interrupt took at its last configuration swap (for tests and
 *  diagnostics), through the seqlock it writes at a swap (servo_link.h): true; false, *out
 *  untouched, when no consistent copy could be read. Background context. */
bool servo_get_active_gains(smrc_gains_t *out);

/** The next tick's law input is NaN (exercises the NOT_FINITE path). Defined only in the
 *  test build servo_app_inject; a production image that calls it fails to link. */
void servo_inject_nan_once(void);

/** A hash of the interrupt's whole state (its variables and both laws' rings), for the fuzz
 *  tests' "a refused frame changes nothing". Defined only in the test build servo_app_inject;
 *  a production image that calls it fails to link. */
uint32_t servo_test_state_hash(void);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_SERVO_H */
