/* SPDX-License-Identifier: MIT */
/*
 * The PIL image: the drive firmware on mps2-an386 with the plant in the image. SysTick runs
 * servo_isr (and the plant's step) at the control rate; this background loop, once per tick,
 * hands the script's frames for the tick to the drive, runs servo_poll, and collects what the
 * drive sent. After the session the law bench runs, then the emulation ends with the session's
 * verdict as exit status (0: every state reached, every command accepted, no fault).
 */
#include <stdint.h>

#include "board_qemu/pil_script.h"
#include "board_qemu/qemu_board.h"
#include "hal/hal_timer.h"
#include "servo/app/servo.h"

static void put_line(const char *s)
{
    int32_t n = 0;
    while (s[n] != '\0') {
        ++n;
    }
    qemu_board_uart_write(s, n);
}

static void put_dec(int32_t v)
{
    char buf[12];
    int32_t n = 0;
    uint32_t u = (v < 0) ? (uint32_t)(-(int64_t)v) : (uint32_t)v;
    do {
        buf[n++] = (char)('0' + (char)(u % 10u));
        u /= 10u;
    } while (u != 0u && n < 11);
    if (v < 0) {
        qemu_board_uart_write("-", 1);
    }
    while (n > 0) {
        --n;
        qemu_board_uart_write(&buf[n], 1);
    }
}

/* Sleep until the tick counter passes done (WFI with PRIMASK set wakes on the pending SysTick,
 * so a tick between the test and the WFI is not slept through). */
static int32_t wait_tick(int32_t done)
{
    for (;;) {
        __asm__ __volatile__("cpsid i" ::: "memory");
        const int32_t t = qemu_board_ticks();
        if (t != done) {
            __asm__ __volatile__("cpsie i" ::: "memory");
            return t;
        }
        __asm__ __volatile__("wfi\n\tcpsie i\n\tisb" ::: "memory");
    }
}

int main(void)
{
    qemu_board_uart_init();
    qemu_board_plant_init();
    pil_script_reset();
#ifdef PIL_LAW_PP
    if (pil_script_boot_smrc_pp() != SERVO_OK) { /* the smrc_pp image: the form derived at boot */
        put_line("pil: the smrc_pp parameters were not saved\n");
        return PIL_EXIT_BOOT_PARAMS;
    }
#endif
    servo_init(); /* starts the control timer last */
    for (int32_t done = 0; done < PIL_TICKS; ++done) {
        if (wait_tick(done) != done + 1) {
            hal_timer_stop();
            put_line("pil: the background missed a tick\n");
            return PIL_EXIT_MISSED_TICK;
        }
        hal_can_frame_t f;
        for (int32_t i = 0; pil_script_frame(done, i, &f); ++i) {
            (void)qemu_board_can_inject(&f);
        }
        servo_poll();
        while (qemu_board_can_take(&f)) {
            pil_script_observe_frame(&f);
        }
        if (qemu_board_ticks() != done + 1) {
            hal_timer_stop();
            put_line("pil: a tick interrupted the background's poll\n");
            return PIL_EXIT_LATE_POLL;
        }
    }
    hal_timer_stop();
    const int32_t bench = pil_law_bench();
    const int32_t result = pil_script_result();
    put_line("pil: ticks=");
    put_dec(qemu_board_ticks());
    put_line(" result=");
    put_dec(result);
    put_line(" law_bench=");
    put_dec(bench);
    put_line("\n");
    return (result != 0) ? result : bench;
}
