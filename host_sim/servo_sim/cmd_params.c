/* SPDX-License-Identifier: MIT */
/* servo_sim params --markdown: the drive's parameter table (k_params, firmware/app/src/params.c)
 * as docs/parameters.md; the docs.parameters_* ctests compare it with the committed file. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "servo/app/params.h"

/* One line per parameter, from the field comments of servo_params_t (params.h), plus the rules
 * servo_cfg.c applies while enabled. The only copy: a parameter without a line here (or a line
 * naming no parameter) makes the command fail, so the generated page cannot miss one. */
typedef struct {
    const char *name;
    const char *text;
} param_text_t;

static const param_text_t k_text[] = {
    {"node_id", "CAN node ID 1..63 (frame ID = 32 node_id + cmd); the acceptance filter follows it"},
    {"ctrl_rate_hz", "control rate; 0 = the board's nominal rate (changed with the timer stopped)"},
    {"rho", "reaching law rho, (0, 1)"},
    {"eps_mm", "reaching law eps"},
    {"delta_mm", "reaching law delta (0: Gao's exponential law)"},
    {"c1", "sliding vector [c1, 1] on [e[k-1], e[k]]"},
    {"dstar_mm", "d* of the SMRC (lag N)"},
    {"d1star_mm", "d1* of the SMC (lag 1)"},
    {"big_delta_mm", "Delta: bound of abs(d - d*) assumed for the SMRC band"},
    {"big_delta1_mm", "Delta1: bound of abs(d1 - d1*) assumed for the SMC band"},
    {"a1", "identified ARX(2,2) model: a1 (default the paper's)"},
    {"a2", "identified ARX(2,2) model: a2"},
    {"b1", "identified ARX(2,2) model: b1"},
    {"b2", "identified ARX(2,2) model: b2"},
    {"cmd_limit_v", "command clamp +-cmd_limit_v (what the rings record is the clamped command)"},
    {"enc_mm_per_count", "encoder resolution"},
    {"pos_min_mm", "soft limit, low; narrowed while enabled only at rest or on the tracking path "
                   "(docs/safety.md)"},
    {"pos_max_mm", "soft limit, high; narrowed while enabled only at rest or on the tracking path "
                   "(docs/safety.md)"},
    {"move_v_max_mm_s", "profile and tracking velocity limit; a change while enabled applies from "
                        "the next command at rest"},
    {"move_a_max_mm_s2", "profile and tracking acceleration limit; a change while enabled applies "
                         "from the next command at rest"},
    {"move_jerk_time_s", "S-curve: acceleration ramps over this time (window within 2048 ticks)"},
    {"follow_err_max_mm", "following-error window"},
    {"follow_err_time_s", "time outside the window before the fault"},
    {"enc_v_max_mm_s", "fastest the axis can move: faster encoder jumps are faults; at least 1.25 "
                       "move_v_max_mm_s"},
    {"host_timeout_s", "host heartbeat timeout while enabled; 0 = off, else at least one tick"},
    {"hb_period_s", "drive heartbeat period (at least one tick)"},
    {"telem_period_s", "telemetry period; 0 = off, else at least one tick"},
    {"band_m", "samples above the band before the band flag"},
    {"meter_recentre", "1: re-centre d* on the measured midpoint each period"},
    {"q_filter", "Q filter on the tracking law's period memory: 0 off (the paper's law), 1 fir3, "
                 "2 fir5, 3 fir9, 4 fir13; refused (state) while TRACKING"},
    {"stall_travel_mm", "stall monitor: reference travel with a standing encoder count that trips "
                        "STALL (0 = off; else at least 4 counts)"},
    {"model_na", "ARX model order of A, 1..4 (a_i past it must be 0; a last a_i = 0 past 2 lowers "
                 "it: raise it first, then set the coefficient)"},
    {"model_nb", "ARX model order of B, 1..4 (b_i past it must be 0; likewise)"},
    {"a3", "identified ARX model: a3 (0 beyond model_na)"},
    {"a4", "identified ARX model: a4 (0 beyond model_na)"},
    {"b3", "identified ARX model: b3 (0 beyond model_nb)"},
    {"b4", "identified ARX model: b4 (0 beyond model_nb)"},
    {"law_form", "0 auto: law (18) where the design step finds it right (ARX(2,2), its zero "
                 "cancelled), smrc_pp elsewhere; 1 law (18) always (ARX(2,2) with abs(b2/b1) < 1 "
                 "only); 2 smrc_pp always"},
    {"sliding_pole_hz", "smrc_pp's dominant sliding pole; 0 = the design step's auto rule; below "
                        "half the control rate"},
};

#define N_TEXT (sizeof k_text / sizeof k_text[0])

static const char *param_text(const char *name)
{
    for (size_t i = 0; i < N_TEXT; ++i) {
        if (strcmp(k_text[i].name, name) == 0) {
            return k_text[i].text;
        }
    }
    return NULL;
}

/* The shortest fixed-point form that reads back as the same float (0.0001, 1000000, -0.8699). */
static void fmt_value(char *buf, size_t len, params_type_t type, float v)
{
    if (type == PARAMS_INT) {
        snprintf(buf, len, "%ld", (long)v);
        return;
    }
    for (int prec = 0; prec <= 12; ++prec) {
        snprintf(buf, len, "%.*f", prec, (double)v);
        if (strtof(buf, NULL) == v) {
            return;
        }
    }
}

static const char *const k_header =
    "<!-- GENERATED by `servo_sim params --markdown` from k_params (firmware/app/src/params.c) and\n"
    "     the descriptions in host_sim/servo_sim/cmd_params.c. Do not edit by hand. Regenerate:\n"
    "     build/<dir>/host_sim/servo_sim params --markdown > docs/parameters.md\n"
    "     (the ctest docs.parameters_match_k_params fails while this file differs). -->\n"
    "# Drive parameters\n\n"
    "Every tunable of the drive, in the order of `k_params` in `firmware/app/src/params.c`: the "
    "index is\n"
    "the CAN protocol's (GET_PARAM, SET_PARAM) and the NVM block's. Types: `f32` IEEE-754 float, "
    "`i32`\n"
    "32-bit integer. \"While enabled\": `refused` rows change only while the amplifier is "
    "disabled\n"
    "(reason `state`); the description names the other rules `servo_cfg.c` applies while "
    "enabled. Besides\n"
    "its range a set is checked whole (see [the safety page](safety.md#parameters-checked-as-a-"
    "set)).\n\n";

static const char *const k_checklist =
    "\n## Adding a parameter: a checklist\n\n"
    "1. Append a row to `k_params` in `firmware/app/src/params.c`. Its order is the protocol (the "
    "CAN\n"
    "   index and the NVM block's layout): append only, never insert, reorder or renumber.\n"
    "2. Add the field to `servo_params_t` in `firmware/app/include/servo/app/params.h`, units in "
    "the\n"
    "   name, with a one-line comment.\n"
    "3. Bump `NVM_BLOCK_VERSION` in `firmware/app/include/servo/app/nvm_block.h` (a block of the "
    "old\n"
    "   layout then boots on defaults with the parameter block fault once).\n"
    "4. If the control interrupt needs it, carry it into the run-time configuration in\n"
    "   `firmware/app/src/servo_derive.c`.\n"
    "5. If it has a rule while enabled (beyond `refused`), add it to `firmware/app/src/servo_cfg.c`; "
    "if it\n"
    "   must be checked against other parameters, to `params_check` in `params.c`.\n"
    "6. Add its description to `k_text` in `host_sim/servo_sim/cmd_params.c` (the command "
    "fails\n"
    "   without one) and regenerate this page: `servo_sim params --markdown > "
    "docs/parameters.md`.\n"
    "7. Nothing to do for the fault campaign: its NVM word counts (`power_loss_save`,\n"
    "   `boot_corrupt_params`) follow `params_count()` and print themselves in the "
    "`FAULT-RESULT` lines.\n";

int cmd_params(int argc, char **argv)
{
    if (argc != 2 || strcmp(argv[1], "--markdown") != 0) {
        cli_fail("params", "usage: servo_sim params --markdown");
    }
    const int32_t n = params_count();
    for (int32_t i = 0; i < n; ++i) {
        if (param_text(params_desc(i)->name) == NULL) {
            cli_fail("params", "parameter %ld '%s' has no description in k_text (cmd_params.c)",
                     (long)i, params_desc(i)->name);
        }
    }
    for (size_t t = 0; t < N_TEXT; ++t) {
        int32_t i = 0;
        while (i < n && strcmp(params_desc(i)->name, k_text[t].name) != 0) {
            ++i;
        }
        if (i == n) {
            cli_fail("params", "description '%s' names no parameter of k_params", k_text[t].name);
        }
    }
    fputs(k_header, stdout);
    printf("| index | name | type | unit | min | max | default | while enabled | description |\n");
    printf("|---|---|---|---|---|---|---|---|---|\n");
    for (int32_t i = 0; i < n; ++i) {
        const params_desc_t *d = params_desc(i);
        char lo[32], hi[32], def[32];
        fmt_value(lo, sizeof lo, d->type, d->min);
        fmt_value(hi, sizeof hi, d->type, d->max);
        fmt_value(def, sizeof def, d->type, d->def);
        printf("| %ld | `%s` | %s | %s | %s | %s | %s | %s | %s |\n", (long)i, d->name,
               d->type == PARAMS_FLOAT ? "f32" : "i32", d->unit, lo, hi, def,
               (d->flags & PARAMS_DISABLED_ONLY) != 0u ? "refused" : "allowed",
               param_text(d->name));
    }
    fputs(k_checklist, stdout);
    return 0;
}
