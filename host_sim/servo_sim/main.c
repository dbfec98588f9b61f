/* SPDX-License-Identifier: MIT */
/* servo_sim: the host simulation program (see README, "servo_sim"). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *help;
} command_t;

static const command_t k_commands[] = {
    {"bounds", cmd_bounds, "bounds of the switching dynamics for --rho --eps --delta --Delta"},
    {"tune", cmd_tune, "eps that minimises Delta_QSM for --rho --delta --Delta"},
    {"run", cmd_run, "simulate a law against a plant (--scenario NAME or explicit options)"},
    {"report", cmd_report, "the paper's tables: bounds and simulated bands (markdown)"},
    {"commission", cmd_commission, "servoctl's commissioning in-process: excite, upload, fit, design, verify"},
    {"drive", cmd_drive, "the drive firmware on the plant, fed by a candump log (CAN in and out)"},
    /* further subcommands: one line each below */
    {"identify", cmd_identify, "least-squares ARX(na,nb) fit, order by validation, from a PRBS/chirp run or a CSV (--out FILE)"},
    {"design", cmd_design, "the design step on a model file: law, surfaces, Q filter, bounds (JSON)"},
    {"params", cmd_params, "the drive's parameter table as markdown (--markdown: docs/parameters.md)"},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: servo_sim <command> [options]\ncommands:\n");
    for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; ++i) {
        fprintf(f, "  %-9s %s\n", k_commands[i].name, k_commands[i].help);
    }
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return CLI_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(stdout);
        return 0;
    }
    for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; ++i) {
        if (strcmp(argv[1], k_commands[i].name) == 0) {
            return k_commands[i].run(argc - 1, argv + 1);
        }
    }
    fprintf(stderr, "servo_sim: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return CLI_EXIT_USAGE;
}
