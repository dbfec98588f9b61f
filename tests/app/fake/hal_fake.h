/* SPDX-License-Identifier: MIT */
/**
 * @file hal_fake.h
 * @brief Recording fake of every hal_*.h function (as Zephyr's can_fake.c): tests set the inputs,
 *        read what the firmware did, and call hal_fake_reset() before each test.
 *
 * Preemption: when preempt_hook is set, it runs once at the preempt_at-th "preemption point"
 * (any HAL call the background makes outside a critical section), modelling the control
 * interrupt arriving there.
 */
#ifndef HAL_FAKE_H
#define HAL_FAKE_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HAL_FAKE_FRAMES 4096
#define HAL_FAKE_NVM_WORDS 512

typedef struct {
    int32_t enc_counts;
    int32_t enc_status;          /* hal_encoder_status_t */
    bool amp_fault;
    bool overrun;
    bool bus_off;
    float cmd_v;                 /* last command */
    int32_t cmd_calls;
    int32_t cmd_nonfinite;       /* commands that were NaN/Inf */
    bool enabled;
    int32_t enable_calls;
    hal_can_frame_t tx[HAL_FAKE_FRAMES];
    int32_t tx_count;
    hal_can_frame_t rx[HAL_FAKE_FRAMES];
    int32_t rx_head, rx_count;
    uint32_t filter_match, filter_mask;
    int32_t rate_hz;
    int32_t nominal_rate_hz;
    uint16_t nvm[HAL_FAKE_NVM_WORDS];
    bool nvm_fail;
    int32_t in_critical;
    int32_t in_isr;              /* set by hal_fake_isr: the interrupt is no preemption point */
    void (*preempt_hook)(void);
    int32_t preempt_at;          /* 1-based point index; 0 = never */
    int32_t preempt_points;      /* points passed so far */
} hal_fake_t;

extern hal_fake_t hal_fake;

/** Everything back to power-on: encoder 0 OK, no faults, queues empty, NVM erased, 100 Hz. */
void hal_fake_reset(void);

/** Run isr as the control interrupt (marks the context for the preemption points). */
void hal_fake_isr(void (*isr)(void));

/** Queue a frame for the drive (the filter applies, as in hardware). */
bool hal_fake_rx(const hal_can_frame_t *frame);

#ifdef __cplusplus
}
#endif

#endif /* HAL_FAKE_H */
