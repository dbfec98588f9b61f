/* SPDX-License-Identifier: MIT */
/*
 * Boot order of the drive and its public read-outs. servo_init runs before either context: it sets
 * up the background's configuration, the handover, the interrupt's state and laws, and starts the
 * control timer last, so the first interrupt finds everything it reads in place.
 */
#include "servo/app/servo.h"

#include "hal/hal_board.h"
#include "hal/hal_can.h"
#include "hal/hal_drive.h"
#include "hal/hal_timer.h"
#include "servo/app/servo_bg.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"

static const servo_bg_t k_bg_zero;

void servo_init(void)
{
    hal_board_init();
    hal_timer_stop(); /* a warm restart: no interrupt while the state is rebuilt */
    hal_drive_set_command(0.0f);
    hal_drive_enable(false);
    g_servo_bg = k_bg_zero;
    const uint16_t boot_faults = servo_cfg_boot();
    servo_link_init();
    servo_isr_init(&g_servo_bg.rt, boot_faults);
    servo_bg_boot(); /* after the recorder's init: the upload reads it */
    hal_can_set_filter((uint32_t)g_servo_bg.node << CAN_CODEC_CMD_BITS, CAN_CODEC_NODE_MASK);
    hal_timer_start(g_servo_bg.rt.rate_hz); /* last */
}

void servo_get_status(servo_status_t *out)
{
    (void)servo_link_status_read(out); /* false: the last consistent copy, never a torn one */
}

const servo_params_t *servo_get_params(void)
{
    return &g_servo_bg.master;
}
