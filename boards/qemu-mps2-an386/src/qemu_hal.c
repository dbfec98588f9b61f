/* SPDX-License-Identifier: MIT */
/*
 * The HAL of the mps2-an386 PIL board. Encoder and drive are bound to the plant model compiled
 * into the image (host_sim's plant code: processor in the loop); the control interrupt is
 * SysTick at the control rate; CAN is two in-memory queues (the script feeds one, the other
 * collects what the drive sends); the NVM is RAM. Every quantity the plant sees is computed as
 * boards/host computes it (encoder: floor(y / res + 0.5); command: the last one written, 0 while
 * disabled), so the image and the host program run the same arithmetic.
 */
#include <math.h>
#include <stddef.h>

#include "board_qemu/mps2.h"
#include "board_qemu/pil_script.h"
#include "board_qemu/qemu_board.h"
#include "hal/hal_board.h"
#include "hal/hal_can.h"
#include "hal/hal_drive.h"
#include "hal/hal_encoder.h"
#include "hal/hal_nvm.h"
#include "hal/hal_timer.h"
#include "servo/app/servo.h"
#include "servo/servo_config.h"
#include "sim/plant.h"
#include "sim/plant_pmslm.h"

#define QEMU_CAN_Q 64
#define QEMU_NVM_WORDS 512

typedef struct {
    hal_can_frame_t q[QEMU_CAN_Q];
    int32_t head, count;
} qemu_q_t;

static plant_t g_plant;
#ifdef PIL_PLANT_PMSLM
static plant_pmslm_t g_pmslm;
#else
static plant_paper_t g_paper;
#endif

static struct {
    int32_t counts; /* the encoder's count, latched when the plant moves (reset, step) */
    float cmd_v;
    bool enabled;
    int32_t rate_hz;
    volatile int32_t ticks;
    volatile bool overrun;
    uint32_t filter_match, filter_mask;
    qemu_q_t rx, tx;
} g_qb;

static uint16_t g_nvm[QEMU_NVM_WORDS];

static bool q_push(qemu_q_t *q, const hal_can_frame_t *f)
{
    if (q->count >= QEMU_CAN_Q) {
        return false;
    }
    q->q[(q->head + q->count) % QEMU_CAN_Q] = *f;
    q->count += 1;
    return true;
}

static bool q_pop(qemu_q_t *q, hal_can_frame_t *f)
{
    if (q->count == 0) {
        return false;
    }
    *f = q->q[q->head];
    q->head = (q->head + 1) % QEMU_CAN_Q;
    q->count -= 1;
    return true;
}

/* ---- the board's own services ---- */

/* The encoder: the plant's measured position to the nearest count, as boards/host computes it
 * in hal_encoder_read. Latched here, when the plant has moved, so the control interrupt's
 * encoder read costs what a quadrature counter's register read does, not a soft-double
 * division (about 750 instructions on the M4F, which would swamp the counts of the firmware). */
static void latch_encoder(void)
{
    const double y = g_plant.ops->measure_mm(g_plant.self);
    const double c = floor(y / PIL_MM_PER_COUNT + 0.5);
    g_qb.counts = (int32_t)c;
}

void qemu_board_plant_init(void)
{
#ifdef PIL_PLANT_PMSLM
    pmslm_params_t p;
    pmslm_params_default(&p);
    if (plant_pmslm_init(&g_plant, &g_pmslm, &p) != 0) {
        qemu_board_exit(PIL_EXIT_PLANT);
    }
#else
    plant_paper_init(&g_plant, &g_paper);
#endif
    /* as host_hal_reset does: at rest at 0 mm, amplifier off */
    g_plant.ops->reset(g_plant.self, 0.0);
    g_plant.ops->set_enable(g_plant.self, false);
    latch_encoder();
    for (int32_t i = 0; i < QEMU_NVM_WORDS; ++i) {
        g_nvm[i] = 0xFFFFu;
    }
}

void qemu_board_step_plant(void)
{
    const double u = g_qb.enabled ? (double)g_qb.cmd_v : 0.0;
    g_plant.ops->step(g_plant.self, u, 0.0);
    latch_encoder();
}

bool qemu_board_can_inject(const hal_can_frame_t *frame)
{
    if ((frame->id & g_qb.filter_mask) != (g_qb.filter_match & g_qb.filter_mask)) {
        return false;
    }
    return q_push(&g_qb.rx, frame);
}

bool qemu_board_can_take(hal_can_frame_t *frame) { return q_pop(&g_qb.tx, frame); }

int32_t qemu_board_ticks(void) { return g_qb.ticks; }

void qemu_board_uart_init(void)
{
    UART0_BAUDDIV = 16u;
    UART0_CTRL = UART_CTRL_TXEN;
}

void qemu_board_uart_write(const char *s, int32_t n)
{
    for (int32_t i = 0; i < n; ++i) {
        while ((UART0_STATE & UART_STATE_TXFULL) != 0u) {
        }
        UART0_DATA = (uint32_t)(unsigned char)s[i] & 0xFFu;
    }
}

void qemu_board_exit(int32_t code)
{
    /* SYS_EXIT_EXTENDED (0x20): r1 -> {ADP_Stopped_ApplicationExit, exit status} */
    static volatile uint32_t block[2];
    block[0] = 0x20026u;
    block[1] = (uint32_t)code;
    register uint32_t r0 __asm__("r0") = 0x20u;
    register volatile uint32_t *r1 __asm__("r1") = block;
    __asm__ __volatile__("bkpt 0xab" : : "r"(r0), "r"(r1) : "memory");
    for (;;) {
    }
}

/* The control interrupt: the drive's tick, its trace line, then the plant's step (the world
 * between this tick and the next). Stops after the session's last tick. */
void SysTick_Handler(void);
void SysTick_Handler(void)
{
    if (g_qb.ticks >= PIL_TICKS) {
        return;
    }
    servo_isr();
    servo_status_t st;
    servo_get_status(&st);
    pil_script_observe_status(&st);
    char line[PIL_TRACE_LINE_MAX];
    const int32_t n = pil_script_trace_line(line, &st);
    qemu_board_uart_write(line, n);
    qemu_board_step_plant();
    if ((SCB_ICSR & SCB_ICSR_PENDSTSET) != 0u) {
        g_qb.overrun = true; /* the next period elapsed before this one was handled */
    }
    g_qb.ticks = g_qb.ticks + 1;
}

/* ---- the HAL ---- */

hal_encoder_status_t hal_encoder_read(int32_t *counts)
{
    *counts = g_qb.counts;
    return HAL_ENCODER_OK;
}

void hal_drive_set_command(float cmd_v) { g_qb.cmd_v = cmd_v; }

/* Out of line: the plant's hook is the indirect call the call-graph check resolves by this name. */
SERVO_NOINLINE void hal_drive_enable(bool on)
{
    g_qb.enabled = on;
    if (g_plant.ops != NULL && g_plant.ops->set_enable != NULL) {
        g_plant.ops->set_enable(g_plant.self, on);
    }
}

bool hal_drive_fault(void) { return false; }

bool hal_can_send(const hal_can_frame_t *frame) { return q_push(&g_qb.tx, frame); }
bool hal_can_receive(hal_can_frame_t *frame) { return q_pop(&g_qb.rx, frame); }

void hal_can_set_filter(uint32_t match, uint32_t mask)
{
    g_qb.filter_match = match;
    g_qb.filter_mask = mask;
}

bool hal_can_bus_off(void) { return false; }

int32_t hal_timer_nominal_rate_hz(void) { return PIL_RATE_HZ; }

void hal_timer_start(int32_t rate_hz)
{
    g_qb.rate_hz = rate_hz;
    SYST_CSR = 0u;
    SYST_RVR = MPS2_SYSCLK_HZ / (uint32_t)rate_hz - 1u;
    SYST_CVR = 0u;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_TICKINT | SYST_CSR_ENABLE;
}

void hal_timer_stop(void)
{
    SYST_CSR = 0u;
    SCB_ICSR = SCB_ICSR_PENDSTCLR;
    __asm__ __volatile__("dsb\n\tisb" ::: "memory");
}

bool hal_timer_take_overrun(void)
{
    if (!g_qb.overrun) {
        return false; /* the usual tick: a load and a branch, no store */
    }
    g_qb.overrun = false;
    return true;
}

int32_t hal_nvm_size_words(void) { return QEMU_NVM_WORDS; }

bool hal_nvm_read(int32_t offset_words, uint16_t *dst, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words + n > QEMU_NVM_WORDS) {
        return false;
    }
    for (int32_t i = 0; i < n; ++i) {
        dst[i] = g_nvm[offset_words + i];
    }
    return true;
}

bool hal_nvm_write(int32_t offset_words, const uint16_t *src, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words + n > QEMU_NVM_WORDS) {
        return false;
    }
    for (int32_t i = 0; i < n; ++i) {
        g_nvm[offset_words + i] = src[i];
    }
    return true;
}

void hal_board_init(void) {}

uint32_t hal_board_critical_enter(void)
{
    uint32_t primask;
    __asm__ __volatile__("mrs %0, primask\n\tcpsid i" : "=r"(primask) : : "memory");
    return primask;
}

void hal_board_critical_exit(uint32_t saved)
{
    __asm__ __volatile__("msr primask, %0" : : "r"(saved) : "memory");
}

void hal_board_barrier(void) { __asm__ __volatile__("dmb" ::: "memory"); }

uint32_t hal_board_time_us(void)
{
    const int32_t rate = (g_qb.rate_hz > 0) ? g_qb.rate_hz : 1;
    return (uint32_t)((int64_t)g_qb.ticks * 1000000 / rate);
}
