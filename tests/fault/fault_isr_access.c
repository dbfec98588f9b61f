/* SPDX-License-Identifier: MIT */
/*
 * White-box access for the fault-injection campaign: the control interrupt's translation unit
 * compiled as it is (firmware/app/src/servo_isr.c, the test build with SERVO_APP_FAULT_INJECTION),
 * plus accessors to its static state, so a test can corrupt one slot of a law's history ring (a
 * memory fault) without any change to the firmware. This object defines every external symbol of
 * servo_isr.c, so the linker never pulls that member out of libservo_app_inject.a: the image holds
 * one copy of the interrupt, this one. Test only.
 */
#ifndef SERVO_APP_FAULT_INJECTION
#define SERVO_APP_FAULT_INJECTION 1
#endif
#include "servo_isr.c"

#include "fault_isr_access.h"

float *fault_ring_slot(int ring, int32_t delay)
{
    const smrc_arx_t *law = (ring == FAULT_RING_TRK) ? &g_isr.trk : &g_isr.smc;
    /* delay 1 = the sample recorded last; a slot the ring does not hold is NULL. */
    return (float *)delay_line_at(&law->hist, delay);
}

int32_t fault_ring_length(int ring)
{
    const smrc_arx_t *law = (ring == FAULT_RING_TRK) ? &g_isr.trk : &g_isr.smc;
    return law->hist.length;
}

int32_t fault_enc_jump_counts(void) { return g_isr.act.enc_jump_counts; }
int32_t fault_follow_ticks(void) { return g_isr.act.follow_ticks; }
int32_t fault_host_timeout_ticks(void) { return g_isr.act.host_timeout_ticks; }
int32_t fault_pos_max_counts(void) { return g_isr.act.pos_max_counts; }
