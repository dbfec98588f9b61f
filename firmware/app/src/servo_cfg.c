/* SPDX-License-Identifier: MIT */
/*
 * The background's configuration: parameters, the tracking request, NVM, and the board settings
 * they imply (CAN filter, control rate). Background context throughout. Every change is checked
 * whole before it is taken (params_check, servo_derive_check, the stored tracking request against
 * the new limits); a refused one changes nothing. The interrupt gets the result through the shadow
 * (servo_link.h) at its next safe point.
 */
#include <stdbool.h>
#include <stddef.h>

#include "hal/hal_can.h"
#include "hal/hal_timer.h"
#include "servo/app/nvm_block.h"
#include "servo/app/servo_bg.h"
#include "servo/app/servo_fault.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"
#include "servo/fmath.h"

#define SERVO_CFG_DSTAR 6  /* parameter index of dstar_mm */
#define SERVO_CFG_D1STAR 7 /* parameter index of d1star_mm */

void servo_cfg_derive(int32_t rate_hz)
{
    servo_bg_t *g = &g_servo_bg;
    servo_derive(&g->master, &g->trk, rate_hz, &g->rt);
    g->rt.excite.window_mm = g->excite_window_mm;
    g->rt.excite.fe_max_mm = g->excite_fe_max_mm;
}

uint16_t servo_cfg_boot(void)
{
    servo_bg_t *g = &g_servo_bg;
    uint16_t boot_faults = 0u;
    g->nominal_rate_hz = hal_timer_nominal_rate_hz();
    params_defaults(&g->master);
    servo_params_t loaded;
    servo_err_t reason = SERVO_OK;
    const nvm_block_status_t nvm = nvm_block_load(&loaded, &reason);
    if (nvm == NVM_BLOCK_LOADED &&
        servo_derive_check(&loaded, servo_derive_rate_hz(&loaded, g->nominal_rate_hz)) == SERVO_OK) {
        g->master = loaded;
    } else {
        g->defaults_loaded = 1;
        boot_faults = (nvm == NVM_BLOCK_BLANK) ? 0u : SERVO_FAULT_PARAM_CRC; /* saved but unusable */
    }
    excite_cfg_t ex;
    excite_cfg_default(&ex, servo_derive_rate_hz(&g->master, g->nominal_rate_hz));
    g->excite_window_mm = ex.window_mm; /* not saved: the defaults at every boot */
    g->excite_fe_max_mm = ex.fe_max_mm;
    servo_cfg_derive(servo_derive_rate_hz(&g->master, g->nominal_rate_hz));
    g->node = (uint16_t)g->master.node_id;
    return boot_faults;
}

/* The tracking request for candidate parameters cand: kept when it still fits, dropped when it
 * does not (or N = 1/(f Ts) changed with the rate) and the drive is not tracking; refused while
 * tracking (the running path must keep fitting). */
static servo_err_t servo_cfg_recheck_trk(const servo_params_t *cand, const servo_status_t *st,
                                         servo_trk_req_t *trk)
{
    const servo_trk_req_t old = g_servo_bg.trk;
    const servo_trk_req_t none = {0, 0.0f, old.offset_mm, 0.0f, 0, 0};
    if (old.ready == 0) {
        *trk = old;
        return SERVO_OK;
    }
    servo_trk_req_t again;
    const int32_t rate = servo_derive_rate_hz(cand, g_servo_bg.nominal_rate_hz);
    const bool fits = rate == g_servo_bg.rt.rate_hz &&
                      servo_derive_tracking(cand, rate, old.amp_mm, old.freq_hz, old.offset_mm, &again) == SERVO_OK &&
                      again.n == old.n && again.frac_q8 == old.frac_q8;
    if (fits) {
        *trk = old;
        return SERVO_OK;
    }
    if (st->state == (uint16_t)SERVO_STATE_TRACKING) {
        return SERVO_E_STATE;
    }
    *trk = none;
    return SERVO_OK;
}

/* While enabled, new soft limits must keep every point the reference can still reach inside them:
 * otherwise the interrupt latches SOFT_LIMIT at once, or when the reference reaches the new limit,
 * and switches the amplifier off at speed. Widening never moves a reachable point out. Narrowing
 * is taken only where that set is known here: a reference at rest (HOLD, POSITIONING: the position,
 * the reference and the running target inside) or on the tracking path (position and reference
 * inside; servo_cfg_recheck_trk then checks the path's reach, trk_ref_stop_reach, under the new
 * limits). While the reference moves otherwise (a move, its approach, a stop) the point where it
 * comes to rest depends on the profile's averaging window, which the interrupt owns: refused
 * (state); narrow once it has come to rest. */
static bool servo_cfg_limits_keep(const servo_params_t *cand, const servo_status_t *st)
{
    if (!servo_mode_enabled((servo_state_t)st->state)) {
        return true;
    }
    const float lo = cand->pos_min_mm;
    const float hi = cand->pos_max_mm;
    if (lo <= g_servo_bg.master.pos_min_mm && hi >= g_servo_bg.master.pos_max_mm) {
        return true; /* widened or unchanged */
    }
    const bool tracking = st->state == (uint16_t)SERVO_STATE_TRACKING;
    if (st->state == (uint16_t)SERVO_STATE_STOPPING || (tracking && st->on_path == 0u) ||
        (!tracking && st->ref_rest == 0u)) {
        return false;
    }
    bool keep = st->pos_mm >= lo && st->pos_mm <= hi && st->ref_mm >= lo && st->ref_mm <= hi;
    if (st->state == (uint16_t)SERVO_STATE_POSITIONING && g_servo_bg.move_target_valid != 0) {
        keep = keep && g_servo_bg.move_target_mm >= lo && g_servo_bg.move_target_mm <= hi;
    }
    return keep;
}

/* Take candidate parameters (already params_check'ed) if they fit the rate and the request. */
static servo_err_t servo_cfg_take(const servo_params_t *cand, const servo_status_t *st)
{
    servo_err_t err = servo_derive_check(cand, servo_derive_rate_hz(cand, g_servo_bg.nominal_rate_hz));
    if (err != SERVO_OK) {
        return err;
    }
    if (!servo_cfg_limits_keep(cand, st)) {
        return SERVO_E_STATE;
    }
    if (st->state == (uint16_t)SERVO_STATE_TRACKING && cand->q_filter != g_servo_bg.master.q_filter) {
        return SERVO_E_STATE; /* a new Q re-weighs the running period memory: not while it runs */
    }
    servo_trk_req_t trk;
    err = servo_cfg_recheck_trk(cand, st, &trk);
    if (err != SERVO_OK) {
        return err;
    }
    g_servo_bg.master = *cand;
    g_servo_bg.trk = trk;
    g_servo_bg.dirty = 1;
    return SERVO_OK;
}

static servo_err_t servo_cfg_tracking(const can_cmd_t *c, const servo_status_t *st)
{
    if (st->state == (uint16_t)SERVO_STATE_TRACKING) {
        return SERVO_E_STATE;
    }
    servo_trk_req_t req;
    const servo_err_t err = servo_derive_tracking(&g_servo_bg.master, g_servo_bg.rt.rate_hz, c->f0, c->f1,
                                                  g_servo_bg.trk.offset_mm, &req);
    if (err != SERVO_OK) {
        return err;
    }
    g_servo_bg.trk = req;
    g_servo_bg.dirty = 1;
    return SERVO_OK;
}

static servo_err_t servo_cfg_offset(const can_cmd_t *c, const servo_status_t *st)
{
    if (st->state == (uint16_t)SERVO_STATE_TRACKING) {
        return SERVO_E_STATE;
    }
    const servo_trk_req_t *old = &g_servo_bg.trk;
    servo_trk_req_t req = *old;
    if (old->ready != 0) {
        const servo_err_t err = servo_derive_tracking(&g_servo_bg.master, g_servo_bg.rt.rate_hz, old->amp_mm,
                                                      old->freq_hz, c->f0, &req);
        if (err != SERVO_OK) {
            return err;
        }
    } else if (!(c->f0 >= g_servo_bg.master.pos_min_mm && c->f0 <= g_servo_bg.master.pos_max_mm)) {
        return SERVO_E_RANGE;
    } else {
        /* no tracking request yet: the offset alone is checked */
    }
    req.offset_mm = c->f0;
    g_servo_bg.trk = req;
    g_servo_bg.dirty = 1;
    return SERVO_OK;
}

static servo_err_t servo_cfg_gains(const can_cmd_t *c, const servo_status_t *st)
{
    servo_params_t cand = g_servo_bg.master;
    cand.rho = c->rho;
    cand.eps_mm = c->eps_mm;
    cand.delta_mm = c->delta_mm;
    const servo_err_t err = params_check(&cand);
    return (err != SERVO_OK) ? err : servo_cfg_take(&cand, st);
}

static servo_err_t servo_cfg_set_param(const can_cmd_t *c, const servo_status_t *st, bool enabled)
{
    const params_desc_t *d = params_desc((int32_t)c->index);
    if (d == NULL) {
        return SERVO_E_UNKNOWN;
    }
    if ((d->flags & PARAMS_DISABLED_ONLY) != 0u && enabled) {
        return SERVO_E_STATE;
    }
    servo_params_t cand = g_servo_bg.master;
    const servo_err_t err = params_set(&cand, (int32_t)c->index, &c->value);
    return (err != SERVO_OK) ? err : servo_cfg_take(&cand, st);
}

static servo_err_t servo_cfg_restore(const can_cmd_t *c, const servo_status_t *st)
{
    servo_params_t loaded;
    if (c->source == 1u) {
        params_defaults(&loaded);
    } else {
        servo_err_t reason = SERVO_OK;
        const nvm_block_status_t nvm = nvm_block_load(&loaded, &reason);
        if (nvm == NVM_BLOCK_BLANK) {
            return SERVO_E_NVM;
        }
        if (nvm != NVM_BLOCK_LOADED) {
            return reason;
        }
    }
    const servo_err_t err = servo_cfg_take(&loaded, st);
    if (err == SERVO_OK) {
        g_servo_bg.defaults_loaded = (c->source == 1u) ? 1 : 0;
    }
    return err;
}

/* EXCITE_CFG: the limits of the next EXCITE (window_mm, fe_max_mm; finite: can_codec), > 0; not
 * while a run runs (it was started with the old ones); handed to the interrupt with the next
 * configuration (rt.excite), which reaches it before a later EXCITE (servo_bg_to_isr). */
static servo_err_t servo_cfg_excite(const can_cmd_t *c, const servo_status_t *st)
{
    if (!(c->f0 > 0.0f) || !(c->f1 > 0.0f)) {
        return SERVO_E_RANGE;
    }
    if (st->excite_state == (uint16_t)EXCITE_RUNNING) {
        return SERVO_E_STATE;
    }
    g_servo_bg.excite_window_mm = c->f0;
    g_servo_bg.excite_fe_max_mm = c->f1;
    g_servo_bg.dirty = 1;
    return SERVO_OK;
}

servo_err_t servo_cfg_command(const can_cmd_t *c, const servo_status_t *st)
{
    const bool enabled = servo_mode_enabled((servo_state_t)st->state);
    switch (c->cmd) {
    case CAN_CMD_SET_TRACKING:
        return servo_cfg_tracking(c, st);
    case CAN_CMD_SET_TRACKING_OFFSET:
        return servo_cfg_offset(c, st);
    case CAN_CMD_SET_GAINS:
        return servo_cfg_gains(c, st);
    case CAN_CMD_SET_PARAM:
        return servo_cfg_set_param(c, st, enabled);
    case CAN_CMD_SAVE:
        return enabled ? SERVO_E_STATE : nvm_block_save(&g_servo_bg.master);
    case CAN_CMD_RESTORE:
        return enabled ? SERVO_E_STATE : servo_cfg_restore(c, st);
    case CAN_CMD_EXCITE_CFG:
        return servo_cfg_excite(c, st);
    default:
        return SERVO_E_UNKNOWN;
    }
}

void servo_cfg_apply_board(void)
{
    servo_bg_t *g = &g_servo_bg;
    const int32_t rate = servo_derive_rate_hz(&g->master, g->nominal_rate_hz);
    if ((uint16_t)g->master.node_id != g->node) {
        /* Only a new node ID moves the filter: reprogramming the receive objects is not free on
         * every port (the F28379D's DCAN rewrites 16 objects), and nothing else changes it. */
        g->node = (uint16_t)g->master.node_id;
        hal_can_set_filter((uint32_t)g->node << CAN_CODEC_CMD_BITS, CAN_CODEC_NODE_MASK);
    }
    if (rate != g->rt.rate_hz) {
        /* A new rate only with the interrupt stopped (the rate is a disabled-only parameter):
         * the first tick at the new rate takes the configuration derived for it. */
        hal_timer_stop();
        servo_cfg_derive(rate);
        servo_link_config_post_stopped(&g->rt);
        block_xfer_set_timeout(&g->xfer, (uint32_t)servo_derive_timeout_ticks(SERVO_BG_XFER_TIMEOUT_S, g->rt.ts_s));
        g->dirty = 0;
        hal_timer_start(rate);
    }
}

void servo_cfg_publish(void)
{
    servo_bg_t *g = &g_servo_bg;
    if (g->dirty == 0 || servo_link_config_pending()) {
        return;
    }
    servo_cfg_derive(servo_derive_rate_hz(&g->master, g->nominal_rate_hz));
    (void)servo_link_config_post(&g->rt); /* free: checked above, and only this context posts */
    g->dirty = 0;
}

void servo_cfg_meter(const servo_status_t *st)
{
    servo_bg_t *g = &g_servo_bg;
    if (st->meter_seq == g->meter_seen) {
        return;
    }
    g->meter_seen = st->meter_seq;
    g->meter_band_mm = servo_derive_band(&g->master, st->meter_delta_mm);
    if (g->master.meter_recentre == 0 || !fmath_is_finite(st->meter_mid_mm)) {
        return;
    }
    const bool repetitive = (st->meter_law == 1u && st->meter_lag > 1);
    const bool smc = (st->meter_law == 0u && st->meter_lag == 1);
    if (!repetitive && !smc) {
        return;
    }
    const int32_t index = repetitive ? SERVO_CFG_DSTAR : SERVO_CFG_D1STAR;
    params_value_t v;
    (void)params_get(&g->master, index, &v);
    v.f = st->meter_mid_mm; /* d_meas is d itself (the law subtracts d*): its midpoint is the d* */
    if (params_set(&g->master, index, &v) == SERVO_OK) {
        g->dirty = 1;
    }
}
