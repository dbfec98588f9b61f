/* SPDX-License-Identifier: MIT */
#include "board_host/host_hal.h"

#include <math.h>
#include <stddef.h>

#include "hal/hal_board.h"
#include "hal/hal_drive.h"
#include "hal/hal_encoder.h"
#include "hal/hal_nvm.h"
#include "hal/hal_timer.h"

#define HOST_CAN_Q 1024
#define HOST_NVM_WORDS 512

typedef struct {
    hal_can_frame_t q[HOST_CAN_Q];
    int32_t head, count;
} host_q_t;

static struct {
    plant_t *plant;
    double mm_per_count;
    int32_t nominal_rate_hz, rate_hz;
    bool timer_running;
    int32_t ticks;
    float cmd_v;
    bool enabled;
    int32_t nonfinite;
    host_hal_dist_fn dist;
    void *dist_ctx;
    bool enc_error, amp_fault, overrun, bus_off;
    int32_t enc_offset;
    bool enc_hold;
    int32_t enc_last;
    uint32_t enc_wrap;
    double out_limit_v;
    int32_t can_rejected;
    uint32_t filter_match, filter_mask;
    host_q_t rx, tx;
} g_host;

static uint16_t g_nvm[HOST_NVM_WORDS];
static bool g_nvm_init;
static int32_t g_nvm_cut_after = -1; /* survives host_hal_reset: a cut spans the "reboot" */
static bool g_nvm_power_lost;

static bool q_push(host_q_t *q, const hal_can_frame_t *f)
{
    if (q->count >= HOST_CAN_Q) {
        return false;
    }
    q->q[(q->head + q->count) % HOST_CAN_Q] = *f;
    q->count += 1;
    return true;
}

static bool q_pop(host_q_t *q, hal_can_frame_t *f)
{
    if (q->count == 0) {
        return false;
    }
    *f = q->q[q->head];
    q->head = (q->head + 1) % HOST_CAN_Q;
    q->count -= 1;
    return true;
}

void host_hal_nvm_erase(void)
{
    for (int32_t i = 0; i < HOST_NVM_WORDS; ++i) {
        g_nvm[i] = 0xFFFFu;
    }
    g_nvm_init = true;
}

void host_hal_nvm_corrupt(int32_t word, uint16_t xor_mask)
{
    if (word >= 0 && word < HOST_NVM_WORDS) {
        g_nvm[word] = (uint16_t)(g_nvm[word] ^ xor_mask);
    }
}

void host_hal_reset(plant_t *plant, double y0_mm, double mm_per_count, int32_t nominal_rate_hz)
{
    if (!g_nvm_init) {
        host_hal_nvm_erase();
    }
    g_host.plant = plant;
    g_host.mm_per_count = mm_per_count;
    g_host.nominal_rate_hz = nominal_rate_hz;
    g_host.rate_hz = 0;
    g_host.timer_running = false;
    g_host.ticks = 0;
    g_host.cmd_v = 0.0f;
    g_host.enabled = false;
    g_host.nonfinite = 0;
    g_host.dist = NULL;
    g_host.dist_ctx = NULL;
    g_host.enc_error = false;
    g_host.amp_fault = false;
    g_host.overrun = false;
    g_host.bus_off = false;
    g_host.enc_offset = 0;
    g_host.enc_hold = false;
    g_host.enc_last = 0;
    g_host.enc_wrap = 0u;
    g_host.out_limit_v = 0.0;
    g_host.can_rejected = 0;
    g_host.filter_match = 0u;
    g_host.filter_mask = 0u;
    g_host.rx.head = g_host.rx.count = 0;
    g_host.tx.head = g_host.tx.count = 0;
    if (plant != NULL) {
        plant->ops->reset(plant->self, y0_mm);
        if (plant->ops->set_enable != NULL) {
            plant->ops->set_enable(plant->self, false);
        }
    }
}

void host_hal_set_disturbance(host_hal_dist_fn fn, void *ctx)
{
    g_host.dist = fn;
    g_host.dist_ctx = ctx;
}

void host_hal_step_plant(void)
{
    if (g_host.plant != NULL) {
        const double w = (g_host.dist != NULL) ? g_host.dist(g_host.ticks, g_host.dist_ctx) : 0.0;
        double u = g_host.enabled ? (double)g_host.cmd_v : 0.0;
        if (g_host.out_limit_v > 0.0) {
            u = (u > g_host.out_limit_v) ? g_host.out_limit_v : ((u < -g_host.out_limit_v) ? -g_host.out_limit_v : u);
        }
        g_host.plant->ops->step(g_host.plant->self, u, w);
    }
    g_host.ticks += 1;
}

int32_t host_hal_ticks(void) { return g_host.ticks; }
int32_t host_hal_rate_hz(void) { return g_host.rate_hz; }
bool host_hal_timer_running(void) { return g_host.timer_running; }
float host_hal_command_v(void) { return g_host.cmd_v; }
bool host_hal_enabled(void) { return g_host.enabled; }
int32_t host_hal_nonfinite_commands(void) { return g_host.nonfinite; }

double host_hal_position_mm(void)
{
    return (g_host.plant != NULL) ? g_host.plant->ops->position_mm(g_host.plant->self) : 0.0;
}

bool host_hal_can_inject(const hal_can_frame_t *frame)
{
    if ((frame->id & g_host.filter_mask) != (g_host.filter_match & g_host.filter_mask)) {
        g_host.can_rejected += 1;
        return false;
    }
    if (!q_push(&g_host.rx, frame)) {
        g_host.can_rejected += 1;
        return false;
    }
    return true;
}

bool host_hal_can_take(hal_can_frame_t *frame) { return q_pop(&g_host.tx, frame); }
void host_hal_set_encoder_error(bool on) { g_host.enc_error = on; }
void host_hal_add_encoder_offset(int32_t counts) { g_host.enc_offset += counts; }
void host_hal_set_amp_fault(bool on) { g_host.amp_fault = on; }
void host_hal_set_overrun(void) { g_host.overrun = true; }
void host_hal_set_bus_off(bool on) { g_host.bus_off = on; }
void host_hal_set_encoder_hold(bool on) { g_host.enc_hold = on; }
void host_hal_set_output_limit(double volts) { g_host.out_limit_v = volts; }
int32_t host_hal_can_rejected(void) { return g_host.can_rejected; }
void host_hal_nvm_cut_after(int32_t words) { g_nvm_cut_after = words; }
bool host_hal_nvm_power_lost(void) { return g_nvm_power_lost; }

void host_hal_nvm_power_restore(void)
{
    g_nvm_cut_after = -1;
    g_nvm_power_lost = false;
}

uint16_t host_hal_nvm_word(int32_t word)
{
    return (word >= 0 && word < HOST_NVM_WORDS) ? g_nvm[word] : 0xFFFFu;
}

/* The count before the preset, in uint32_t (wraps like a 32-bit counter). */
static uint32_t host_encoder_base(void)
{
    const double y = (g_host.plant != NULL) ? g_host.plant->ops->measure_mm(g_host.plant->self) : 0.0;
    const double c = floor(y / g_host.mm_per_count + 0.5);
    return (uint32_t)(int32_t)c + (uint32_t)g_host.enc_offset;
}

void host_hal_encoder_preset(int32_t raw_counts)
{
    g_host.enc_wrap = (uint32_t)raw_counts - host_encoder_base();
}

/* ---- the HAL ---- */

hal_encoder_status_t hal_encoder_read(int32_t *counts)
{
    if (g_host.enc_hold) {
        *counts = g_host.enc_last; /* stuck: the counter does not move */
        return g_host.enc_error ? HAL_ENCODER_ERROR : HAL_ENCODER_OK;
    }
    /* Modulo 2^32 as a hardware counter (without a preset or a wrap: the same value as
     * (int32_t)c + enc_offset). */
    const uint32_t raw = host_encoder_base() + g_host.enc_wrap;
    *counts = (raw <= 0x7FFFFFFFu) ? (int32_t)raw : -(int32_t)(~raw) - 1;
    g_host.enc_last = *counts;
    return g_host.enc_error ? HAL_ENCODER_ERROR : HAL_ENCODER_OK;
}

void hal_drive_set_command(float cmd_v)
{
    if (!isfinite(cmd_v)) {
        g_host.nonfinite += 1;
    }
    g_host.cmd_v = cmd_v;
}

void hal_drive_enable(bool on)
{
    g_host.enabled = on;
    if (g_host.plant != NULL && g_host.plant->ops->set_enable != NULL) {
        g_host.plant->ops->set_enable(g_host.plant->self, on);
    }
}

bool hal_drive_fault(void) { return g_host.amp_fault; }

bool hal_can_send(const hal_can_frame_t *frame) { return q_push(&g_host.tx, frame); }
bool hal_can_receive(hal_can_frame_t *frame) { return q_pop(&g_host.rx, frame); }

void hal_can_set_filter(uint32_t match, uint32_t mask)
{
    g_host.filter_match = match;
    g_host.filter_mask = mask;
}

bool hal_can_bus_off(void) { return g_host.bus_off; }

int32_t hal_timer_nominal_rate_hz(void) { return g_host.nominal_rate_hz; }
void hal_timer_start(int32_t rate_hz)
{
    g_host.rate_hz = rate_hz;
    g_host.timer_running = true;
}

void hal_timer_stop(void) { g_host.timer_running = false; }

bool hal_timer_take_overrun(void)
{
    if (!g_host.overrun) {
        return false; /* the usual tick: a load and a branch, no store */
    }
    g_host.overrun = false;
    return true;
}

int32_t hal_nvm_size_words(void) { return HOST_NVM_WORDS; }

bool hal_nvm_read(int32_t offset_words, uint16_t *dst, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words + n > HOST_NVM_WORDS) {
        return false;
    }
    for (int32_t i = 0; i < n; ++i) {
        dst[i] = g_nvm[offset_words + i];
    }
    return true;
}

bool hal_nvm_write(int32_t offset_words, const uint16_t *src, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words + n > HOST_NVM_WORDS) {
        return false;
    }
    if (g_nvm_power_lost) {
        return false; /* the power is gone: nothing changes */
    }
    if (g_nvm_cut_after >= 0) {
        for (int32_t i = 0; i < n; ++i) {
            g_nvm[offset_words + i] = 0xFFFFu; /* flash: the range is erased first */
        }
        for (int32_t i = 0; i < n; ++i) {
            if (g_nvm_cut_after == 0) {
                g_nvm_power_lost = true; /* the rest of the range stays erased */
                return false;
            }
            g_nvm_cut_after -= 1;
            g_nvm[offset_words + i] = src[i];
        }
        return true; /* the cut falls after this write (budget >= n): programmed whole */
    }
    for (int32_t i = 0; i < n; ++i) {
        g_nvm[offset_words + i] = src[i];
    }
    return true;
}

void hal_board_init(void) {}
uint32_t hal_board_critical_enter(void) { return 0u; }
void hal_board_critical_exit(uint32_t saved) { (void)saved; }
void hal_board_barrier(void) { __asm__ __volatile__("" ::: "memory"); }

uint32_t hal_board_time_us(void)
{
    const int32_t rate = (g_host.rate_hz > 0) ? g_host.rate_hz : 1;
    return (uint32_t)((int64_t)g_host.ticks * 1000000 / rate);
}
