/* SPDX-License-Identifier: MIT */
/**
 * @file commands.h
 * @brief servo_sim subcommands. Each takes the arguments after its name (argv[0] = the name),
 *        prints machine-readable results on stdout and returns the exit status.
 */
#ifndef SERVO_SIM_COMMANDS_H
#define SERVO_SIM_COMMANDS_H

int cmd_bounds(int argc, char **argv);
int cmd_tune(int argc, char **argv);
int cmd_run(int argc, char **argv);
int cmd_report(int argc, char **argv);
int cmd_drive(int argc, char **argv);
int cmd_identify(int argc, char **argv);
int cmd_params(int argc, char **argv);
int cmd_design(int argc, char **argv);
int cmd_commission(int argc, char **argv);

#endif /* SERVO_SIM_COMMANDS_H */
