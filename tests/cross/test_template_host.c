/* SPDX-License-Identifier: MIT */
/*
 * cross.template_on_host: the board template (boards/template) with the whole drive on the
 * host. The template is what a new port starts from, so it must stay complete and correct:
 * servo_init runs on it, the control interrupt ticks, and the boards/common modules it calls
 * (timer_period, dac_code, frame_queue, nvm_image) give the values the ports' own tests check.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "board_template/board.h"
#include "hal/hal_can.h"
#include "hal/hal_drive.h"
#include "hal/hal_nvm.h"
#include "hal/hal_timer.h"
#include "servo/app/servo.h"

static int g_checks, g_fail;
#define CHECK(cond, ...)                                 \
    do {                                                 \
        ++g_checks;                                      \
        if (!(cond)) {                                   \
            ++g_fail;                                    \
            printf("FAIL %s:%d: ", __FILE__, __LINE__); \
            printf(__VA_ARGS__);                         \
            printf("\n");                                \
        }                                                \
    } while (0)

static void check_boot_and_ticks(void)
{
    servo_init();
    CHECK(g_template_regs.timer_running, "servo_init starts the timer");
    CHECK(g_template_regs.timer_prescale * g_template_regs.timer_period == 1000000u,
          "100 Hz from 100 MHz: prescale %u x period %u", (unsigned)g_template_regs.timer_prescale,
          (unsigned)g_template_regs.timer_period);
    CHECK(g_template_regs.timer_prescale == 16u && g_template_regs.timer_period == 62500u,
          "the smallest exact prescaler: 16 x 62500");
    CHECK(g_template_regs.dac_code == 2048u && !g_template_regs.drive_enable_pin, "0 V, disabled after boot");
    CHECK(g_template_regs.irq_mask == 0u, "interrupts enabled at the end of hal_board_init");
    for (int i = 0; i < 5; ++i) {
        board_timer_isr();
        servo_poll();
    }
    servo_status_t st;
    servo_get_status(&st);
    CHECK(st.tick == 5u, "five control ticks (got %u)", (unsigned)st.tick);
    CHECK(g_template_regs.dac_code == 2048u, "disabled: the command stays 0 V");
}

static void check_timer(void)
{
    hal_timer_start(0);
    CHECK(g_template_regs.timer_prescale * g_template_regs.timer_period == 100000000u, "rate 0 -> 1 Hz");
    CHECK(g_template_regs.timer_period <= 65536u, "period in 16 bits");
    hal_timer_start(1000000);
    CHECK(g_template_regs.timer_prescale * g_template_regs.timer_period == 2500u, "rate clamped to 40 kHz");
    hal_timer_stop();
    CHECK(!g_template_regs.timer_running, "stopped");
}

static void check_dac(void)
{
    const float v[] = {10.0f, -10.0f, 0.0f, 25.0f, -25.0f, 1.0f, NAN};
    const uint16_t code[] = {4095u, 1u, 2048u, 4095u, 1u, 2253u, 2048u};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i) {
        hal_drive_set_command(v[i]);
        CHECK(g_template_regs.dac_code == code[i], "%g V -> %u (want %u)", (double)v[i],
              (unsigned)g_template_regs.dac_code, (unsigned)code[i]);
    }
}

static void check_can_order(void)
{
    hal_can_frame_t f, g;
    while (template_can_take_sent(&g)) {
    }
    memset(&f, 0, sizeof f);
    int sent = 0;
    for (uint32_t id = 1u; id <= 20u; ++id) {
        f.id = id;
        sent += hal_can_send(&f) ? 1 : 0;
    }
    CHECK(sent == 16, "the queue holds 16 frames (took %d)", sent);
    for (uint32_t id = 1u; id <= 16u; ++id) {
        CHECK(template_can_take_sent(&g) && g.id == id, "sent in order: %u", (unsigned)id);
    }
    CHECK(!template_can_take_sent(&g), "then empty");
    hal_can_set_filter(0x120u, 0x7F0u);
    f.id = 0x123u;
    CHECK(template_can_deliver(&f), "a frame for the node is received");
    f.id = 0x223u;
    CHECK(!template_can_deliver(&f), "another node's frame is filtered out");
    CHECK(hal_can_receive(&g) && g.id == 0x123u && !hal_can_receive(&g), "received once");
    CHECK(!hal_can_bus_off(), "the bit timing exists for 100 MHz: on the bus");
}

static void check_nvm(void)
{
    const uint16_t w[8] = {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u};
    uint16_t r[8];
    CHECK(hal_nvm_size_words() == 256, "256 words");
    CHECK(hal_nvm_write(124, w, 8) && hal_nvm_read(124, r, 8) && memcmp(w, r, sizeof w) == 0, "across both regions");
    CHECK(g_template_regs.flash[124] == 1u && g_template_regs.flash[131] == 8u, "in the flash");
    CHECK(!hal_nvm_write(250, w, 8) && !hal_nvm_read(-1, r, 1) && !hal_nvm_read(0, r, -1), "out of range refused");
    g_template_regs.flash_fail = true;
    const uint16_t z[2] = {0u, 0u};
    CHECK(!hal_nvm_write(0, z, 2), "a failed rewrite is reported");
    CHECK(hal_nvm_read(0, r, 2) && r[0] == g_template_regs.flash[0], "and the image follows the flash");
}

int main(void)
{
    check_boot_and_ticks();
    check_timer();
    check_dac();
    check_can_order();
    check_nvm();
    printf("template on host: %d checks, %d failed\n", g_checks, g_fail);
    return g_fail == 0 ? 0 : 1;
}
