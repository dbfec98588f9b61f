/* SPDX-License-Identifier: MIT */
/*
 * The PIL session on the host: the same firmware (servo_app), the host board (boards/host) on
 * the same plant code, the same script (boards/qemu-mps2-an386/src/pil_script.c), tick for tick
 * in the order the image runs it: servo_isr, trace line, plant step, the script's frames,
 * servo_poll, the drive's frames. `pil_host paper|pmslm|paper_pp` writes the trace on stdout and
 * exits with pil_script_result (0: the session reached its states, every command accepted, no
 * fault); paper_pp is the paper plant with the smrc_pp form (pil_script_boot_smrc_pp, as the
 * pil_paper_pp image does before servo_init).
 */
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "board_host/host_hal.h"
#include "board_qemu/pil_script.h"
#include "servo/app/servo.h"
#include "sim/plants.h"

int main(int argc, char **argv)
{
    if (argc != 2 ||
        (strcmp(argv[1], "paper") != 0 && strcmp(argv[1], "pmslm") != 0 && strcmp(argv[1], "paper_pp") != 0)) {
        fprintf(stderr, "usage: pil_host paper|pmslm|paper_pp\n");
        return 2;
    }
    const bool pp = strcmp(argv[1], "paper_pp") == 0;
    plant_t plant;
    if (sim_plant_open(pp ? "paper" : argv[1], &plant) != 0) {
        fprintf(stderr, "pil_host: no plant '%s'\n", argv[1]);
        return 2;
    }
    host_hal_reset(&plant, 0.0, PIL_MM_PER_COUNT, PIL_RATE_HZ);
    pil_script_reset();
    if (pp && pil_script_boot_smrc_pp() != SERVO_OK) {
        fprintf(stderr, "pil_host: the smrc_pp parameters were not saved\n");
        return 2;
    }
    servo_init();
    for (int32_t k = 0; k < PIL_TICKS; ++k) {
        servo_isr();
        servo_status_t st;
        servo_get_status(&st);
        pil_script_observe_status(&st);
        char line[PIL_TRACE_LINE_MAX];
        (void)pil_script_trace_line(line, &st);
        fputs(line, stdout);
        host_hal_step_plant();
        hal_can_frame_t f;
        for (int32_t i = 0; pil_script_frame(k, i, &f); ++i) {
            (void)host_hal_can_inject(&f);
        }
        servo_poll();
        while (host_hal_can_take(&f)) {
            pil_script_observe_frame(&f);
        }
    }
    const int32_t result = pil_script_result();
    printf("pil: ticks=%d result=%d\n", (int)PIL_TICKS, (int)result);
    return (int)result;
}
