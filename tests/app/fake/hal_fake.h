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
    int32_t tx_count;            /* frames hal_can_send accepted, in transmit order */
    int32_t tx_capacity;         /* the controller's transmit queue: 0 (the reset value) =
                                    never full; else hal_can_send refuses while
                                    tx_count - tx_sent frames wait in it */
    int32_t tx_sent;             /* of tx[0..tx_count), those the bus has transmitted
                                    (hal_fake_can_transmit); only counted when tx_capacity > 0 */
    hal_can_frame_t rx[HAL_FAKE_FRAMES];
    int32_t rx_head, rx_count;
    uint32_t filter_match, filter_mask;
    int32_t rate_hz;             /* rate of the last hal_timer_start */
    bool timer_running;          /* between hal_timer_start and hal_timer_stop */
    int32_t timer_starts;        /* hal_timer_start calls */
    int32_t rate_changes_running;/* hal_timer_start while already running (a live reprogram) */
    int32_t isr_while_stopped;   /* hal_fake_isr calls while the timer was stopped */
    void (*on_timer_start)(void);/* runs right after hal_timer_start: the first interrupt at once */
    int32_t nominal_rate_hz;
    uint16_t nvm[HAL_FAKE_NVM_WORDS];
    bool nvm_fail;
    int32_t nvm_cut_after_words; /* power cut: words hal_nvm_write may still program; -1 = never.
                                    A write first erases its n words (0xFFFF, as flash does), then
                                    programs them in order; when the budget runs out it stops,
                                    sets nvm_power_lost and returns false: the rest stays erased */
    int32_t nvm_size_words;      /* what hal_nvm_size_words reports and read/write allow;
                                    0 (the reset value) = HAL_FAKE_NVM_WORDS */
    int32_t nvm_stuck_word;      /* a worn cell: word index + 1 whose programming leaves
                                    nvm_stuck_bits at 1 (the write still reports success);
                                    0 = none */
    uint16_t nvm_stuck_bits;
    bool nvm_power_lost;         /* set by a cut: later writes change nothing and return false
                                    (the power is gone); a test "reboots" by clearing it and
                                    setting nvm_cut_after_words back to -1 */
    int32_t in_critical;
    int32_t in_isr;              /* set by hal_fake_isr: the interrupt is no preemption point */
    void (*preempt_hook)(void);
    int32_t preempt_at;          /* 1-based point index; 0 = never */
    int32_t preempt_points;      /* points passed so far */
} hal_fake_t;

extern hal_fake_t hal_fake;

/** Everything back to power-on: encoder 0 OK, no faults, queues empty, NVM erased and no
 *  power cut (nvm_cut_after_words = -1), 100 Hz. */
void hal_fake_reset(void);

/** Run isr as the control interrupt (marks the context for the preemption points). */
void hal_fake_isr(void (*isr)(void));

/** Queue a frame for the drive (the filter applies, as in hardware). */
bool hal_fake_rx(const hal_can_frame_t *frame);

/** Queue a frame past the acceptance filter (a controller whose filter is wider than asked). */
bool hal_fake_rx_unfiltered(const hal_can_frame_t *frame);

/** The bus transmits the n oldest frames waiting in the transmit queue (see tx_capacity). */
void hal_fake_can_transmit(int32_t n);

/** Frames waiting in the transmit queue (accepted, not yet transmitted). */
int32_t hal_fake_tx_waiting(void);

#ifdef __cplusplus
}
#endif

#endif /* HAL_FAKE_H */
