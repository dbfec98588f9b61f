/* SPDX-License-Identifier: MIT */
/* Accessors to the control interrupt's static state (fault_isr_access.c). Test only. */
#ifndef FAULT_ISR_ACCESS_H
#define FAULT_ISR_ACCESS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FAULT_RING_SMC 0 /* the N = 1 law's ring (HOLD, POSITIONING, STOPPING) */
#define FAULT_RING_TRK 1 /* the tracking law's ring */

/** The (y, u) floats of the sample recorded `delay` records ago (1 = last); NULL if not held. */
float *fault_ring_slot(int ring, int32_t delay);
/** Samples the ring keeps (N + 1). */
int32_t fault_ring_length(int ring);
/** Derived limits the interrupt is using. */
int32_t fault_enc_jump_counts(void);
int32_t fault_follow_ticks(void);
int32_t fault_host_timeout_ticks(void);
int32_t fault_pos_max_counts(void);

#ifdef __cplusplus
}
#endif

#endif
