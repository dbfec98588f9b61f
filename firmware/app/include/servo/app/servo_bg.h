/* SPDX-License-Identifier: MIT */
/**
 * @file servo_bg.h
 * @brief The background loop's own state and the functions its files share (servo_bg.c: CAN
 *        receive, dispatch, replies, heartbeat and telemetry; servo_cfg.c: parameters, the
 *        tracking request, NVM, the board settings they imply). Owned by the background: the
 *        interrupt never reads it. Internal to the drive application.
 */
#ifndef SERVO_APP_SERVO_BG_H
#define SERVO_APP_SERVO_BG_H

#include <stdint.h>

#include "hal/hal_can.h"
#include "servo/app/block_xfer.h"
#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/servo.h"
#include "servo/app/servo_derive.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Frames waiting their turn in the background (order kept); one more is refused busy. */
#define SERVO_BG_RXQ 16
/** Answers (REPLY, PARAM_VALUE, GET_STATUS's HEARTBEAT) owed and not yet taken by the controller;
 *  at this many the background reads no more frames. */
#define SERVO_BG_TXQ 8

/** A frame waiting its turn. */
typedef struct {
    hal_can_frame_t frame;
    int32_t mode;    /**< a mode command (ENABLE, CLEAR_FAULTS, SET_MODE, MOVE_TO) */
    int32_t aborted; /**< an ESTOP or DISABLE came after it: refused (SERVO_E_ABORTED) */
} servo_bg_rx_t;

/** The background's state. */
typedef struct {
    servo_params_t master;    /**< the parameters (what SAVE writes) */
    servo_trk_req_t trk;      /**< the tracking request */
    servo_rt_t rt;            /**< last derived from master and trk */
    int32_t nominal_rate_hz;  /**< the board's */
    int32_t dirty;            /**< master or trk changed since the last hand-over */
    int32_t in_flight;        /**< commands queued to the interrupt, not yet answered */
    servo_bg_rx_t rxq[SERVO_BG_RXQ]; /**< frames that must wait (ordering), oldest at rxq_head */
    int32_t rxq_head, rxq_count;
    hal_can_frame_t txq[SERVO_BG_TXQ]; /**< answers the controller refused, oldest at txq_head */
    int32_t txq_head, txq_count;
    int32_t estop_due;        /**< ESTOPs read, answered once the interrupt has taken the request */
    int32_t disable_due;      /**< DISABLEs read, likewise */
    int32_t defaults_loaded;
    int32_t bus_off_seen;
    uint16_t node;
    uint32_t last_hb_tick, last_telem_tick;
    int32_t hb_sent;
    uint16_t hb_state, hb_faults, hb_flags;
    uint32_t meter_seen;
    float meter_band_mm;
    float move_target_mm;      /**< target of the last MOVE_TO the interrupt accepted */
    int32_t move_target_valid; /**< a MOVE_TO was accepted since boot */
    float excite_window_mm;    /**< EXCITE_CFG's window for the next EXCITE (boot: excite_cfg_default's) */
    float excite_fe_max_mm;    /**< ... and its following-error limit; both reach the interrupt in rt */
    block_xfer_t xfer;         /**< the block upload server (object 0: the recorder's capture) */
} servo_bg_t;

/** Block upload: host silence that aborts a transfer (block_xfer's timeout). */
#define SERVO_BG_XFER_TIMEOUT_S 3.0f
/** Block upload: segments one servo_poll sends at most (bounds the background slice). */
#define SERVO_BG_XFER_FRAMES 8

extern servo_bg_t g_servo_bg;

/** Boot, after servo_isr_init (the recorder exists): the block upload server with its timeout and
 *  the recorder's capture as object 0. Background context before the control timer starts. */
void servo_bg_boot(void);

/** Derive rt from master and trk at rate_hz and put the background's excitation limits in
 *  (every derivation goes through here). Background context. */
void servo_cfg_derive(int32_t rate_hz);

/** Boot: parameters from NVM (defaults when blank or unusable), derived configuration, node.
 *  Returns the boot faults. Background context, before the control timer starts. */
uint16_t servo_cfg_boot(void);

/**
 * A configuration command (SET_TRACKING, SET_TRACKING_OFFSET, SET_GAINS, SET_PARAM, SAVE,
 * RESTORE) against the settled state st: SERVO_OK (applied) or the reason (nothing changed).
 * Background context.
 */
servo_err_t servo_cfg_command(const can_cmd_t *c, const servo_status_t *st);

/** After the REPLY of a successful SET_PARAM/RESTORE: node filter and control rate. Background context. */
void servo_cfg_apply_board(void);

/** Hand a changed configuration to the interrupt when the shadow is free. Background context. */
void servo_cfg_publish(void);

/** A new disturbance-meter result: its band, and the optional re-centring of d*. Background context. */
void servo_cfg_meter(const servo_status_t *st);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_SERVO_BG_H */
