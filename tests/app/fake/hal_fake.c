/* SPDX-License-Identifier: MIT */
#include "hal_fake.h"

#include <math.h>
#include <string.h>

#include "hal/hal_board.h"
#include "hal/hal_drive.h"
#include "hal/hal_encoder.h"
#include "hal/hal_nvm.h"
#include "hal/hal_timer.h"

hal_fake_t hal_fake;

void hal_fake_reset(void)
{
    memset(&hal_fake, 0, sizeof hal_fake);
    hal_fake.nominal_rate_hz = 100;
    for (int32_t i = 0; i < HAL_FAKE_NVM_WORDS; ++i) {
        hal_fake.nvm[i] = 0xFFFFu;
    }
    hal_fake.nvm_cut_after_words = -1;
}

static void fake_point(void)
{
    if (hal_fake.in_critical != 0 || hal_fake.in_isr != 0 || hal_fake.preempt_hook == NULL) {
        return;
    }
    hal_fake.preempt_points += 1;
    if (hal_fake.preempt_points == hal_fake.preempt_at) {
        hal_fake.preempt_hook();
    }
}

void hal_fake_isr(void (*isr)(void))
{
    if (!hal_fake.timer_running) {
        hal_fake.isr_while_stopped += 1;
    }
    hal_fake.in_isr += 1;
    isr();
    hal_fake.in_isr -= 1;
}

bool hal_fake_rx(const hal_can_frame_t *frame)
{
    if ((frame->id & hal_fake.filter_mask) != (hal_fake.filter_match & hal_fake.filter_mask)) {
        return false;
    }
    return hal_fake_rx_unfiltered(frame);
}

bool hal_fake_rx_unfiltered(const hal_can_frame_t *frame)
{
    if (hal_fake.rx_count >= HAL_FAKE_FRAMES) {
        return false;
    }
    hal_fake.rx[(hal_fake.rx_head + hal_fake.rx_count) % HAL_FAKE_FRAMES] = *frame;
    hal_fake.rx_count += 1;
    return true;
}

hal_encoder_status_t hal_encoder_read(int32_t *counts)
{
    *counts = hal_fake.enc_counts;
    return (hal_encoder_status_t)hal_fake.enc_status;
}

void hal_drive_set_command(float cmd_v)
{
    hal_fake.cmd_v = cmd_v;
    hal_fake.cmd_calls += 1;
    if (!isfinite(cmd_v)) {
        hal_fake.cmd_nonfinite += 1;
    }
}

void hal_drive_enable(bool on)
{
    hal_fake.enabled = on;
    hal_fake.enable_calls += 1;
}

bool hal_drive_fault(void) { return hal_fake.amp_fault; }

bool hal_can_send(const hal_can_frame_t *frame)
{
    fake_point();
    if (hal_fake.tx_count >= HAL_FAKE_FRAMES) {
        return false;
    }
    if (hal_fake.tx_capacity > 0 && hal_fake_tx_waiting() >= hal_fake.tx_capacity) {
        return false; /* the transmit queue is full */
    }
    hal_fake.tx[hal_fake.tx_count++] = *frame;
    return true;
}

void hal_fake_can_transmit(int32_t n)
{
    const int32_t sent = hal_fake.tx_sent + n;
    hal_fake.tx_sent = (sent < hal_fake.tx_count) ? sent : hal_fake.tx_count;
}

int32_t hal_fake_tx_waiting(void)
{
    return hal_fake.tx_count - hal_fake.tx_sent;
}

bool hal_can_receive(hal_can_frame_t *frame)
{
    fake_point();
    if (hal_fake.rx_count == 0) {
        return false;
    }
    *frame = hal_fake.rx[hal_fake.rx_head];
    hal_fake.rx_head = (hal_fake.rx_head + 1) % HAL_FAKE_FRAMES;
    hal_fake.rx_count -= 1;
    return true;
}

void hal_can_set_filter(uint32_t match, uint32_t mask)
{
    hal_fake.filter_match = match;
    hal_fake.filter_mask = mask;
}

bool hal_can_bus_off(void) { return hal_fake.bus_off; }
int32_t hal_timer_nominal_rate_hz(void) { return hal_fake.nominal_rate_hz; }
void hal_timer_start(int32_t rate_hz)
{
    if (hal_fake.timer_running) {
        hal_fake.rate_changes_running += 1;
    }
    hal_fake.rate_hz = rate_hz;
    hal_fake.timer_running = true;
    hal_fake.timer_starts += 1;
    if (hal_fake.on_timer_start != NULL) {
        hal_fake.on_timer_start();
    }
}

void hal_timer_stop(void) { hal_fake.timer_running = false; }

bool hal_timer_take_overrun(void)
{
    const bool o = hal_fake.overrun;
    hal_fake.overrun = false;
    return o;
}

int32_t hal_nvm_size_words(void)
{
    const int32_t s = hal_fake.nvm_size_words;
    return (s > 0 && s < HAL_FAKE_NVM_WORDS) ? s : HAL_FAKE_NVM_WORDS;
}

bool hal_nvm_read(int32_t offset_words, uint16_t *dst, int32_t n)
{
    if (hal_fake.nvm_fail || offset_words < 0 || n < 0 || offset_words + n > hal_nvm_size_words()) {
        return false;
    }
    memcpy(dst, &hal_fake.nvm[offset_words], (size_t)n * sizeof *dst);
    return true;
}

bool hal_nvm_write(int32_t offset_words, const uint16_t *src, int32_t n)
{
    if (hal_fake.nvm_fail || hal_fake.nvm_power_lost || offset_words < 0 || n < 0 ||
        offset_words + n > hal_nvm_size_words()) {
        return false;
    }
    for (int32_t i = 0; i < n; ++i) {
        hal_fake.nvm[offset_words + i] = 0xFFFFu; /* erase first, as flash does */
    }
    for (int32_t i = 0; i < n; ++i) {
        if (hal_fake.nvm_cut_after_words == 0) {
            hal_fake.nvm_power_lost = true; /* power cut: the rest of the range stays erased */
            return false;
        }
        if (hal_fake.nvm_cut_after_words > 0) {
            hal_fake.nvm_cut_after_words -= 1;
        }
        hal_fake.nvm[offset_words + i] = src[i];
        if (offset_words + i + 1 == hal_fake.nvm_stuck_word) {
            hal_fake.nvm[offset_words + i] = (uint16_t)(src[i] | hal_fake.nvm_stuck_bits);
        }
    }
    return true;
}

void hal_board_init(void) {}

uint32_t hal_board_critical_enter(void)
{
    fake_point();
    hal_fake.in_critical += 1;
    return 0u;
}

void hal_board_critical_exit(uint32_t saved)
{
    (void)saved;
    hal_fake.in_critical -= 1;
    fake_point();
}

void hal_board_barrier(void)
{
    fake_point();
}

uint32_t hal_board_time_us(void) { return 0u; }
