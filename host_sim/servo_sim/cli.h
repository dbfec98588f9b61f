/* SPDX-License-Identifier: MIT */
/**
 * @file cli.h
 * @brief Strict option parsing and JSON output helpers shared by the servo_sim subcommands.
 *        Bad input exits with status 2 and one message on stderr.
 */
#ifndef SERVO_SIM_CLI_H
#define SERVO_SIM_CLI_H

#include <stdint.h>
#include <stdio.h>

/** Exit status for bad options, bad files and refused parameters. */
#define CLI_EXIT_USAGE 2

/** Print "servo_sim <cmd>: <message>" on stderr and exit(2). */
void cli_fail(const char *cmd, const char *fmt, ...);

/** The value after argv[*i] (advancing *i), or cli_fail when missing. */
const char *cli_value(const char *cmd, int argc, char **argv, int *i);

/** Parse a finite number or cli_fail naming the option. */
double cli_double(const char *cmd, const char *opt, const char *text);

/** Parse an integer in [lo, hi] or cli_fail naming the option. */
int32_t cli_int(const char *cmd, const char *opt, const char *text, int32_t lo, int32_t hi);

/**
 * --axis NAME=VALUE: set one constant of the pmslm plant for every later sim_plant_open
 * ("pmslm"), starting from the calibrated defaults; cli_fail with the reason when refused.
 */
void cli_axis(const char *cmd, const char *assignment);

/** A JSON number, or null when x is not finite. */
void json_num(FILE *f, double x);

/** "key": number, with a leading comma unless first. */
void json_kv(FILE *f, int *first, const char *key, double x);

/** "key": "string" (string is emitted as is: callers pass identifiers only). */
void json_ks(FILE *f, int *first, const char *key, const char *s);

/** "key": [a0, a1, ...]. */
void json_karr(FILE *f, int *first, const char *key, const double *a, int32_t n);

#endif /* SERVO_SIM_CLI_H */
