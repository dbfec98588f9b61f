/* SPDX-License-Identifier: MIT */
/*
 * servoctl_main: options, the command (or a script's commands) checked in full, then one session
 * on the bus executing them in order. The verbs are the table in commands.c; arguments are read
 * in args.c, the bus in bus.c.
 */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "servoctl_internal.h"

/* One command; its output on out, a refusal or silence on err. */
static int servoctl_exec(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    s->line = cmd->line;
    /* a script is expanded before execution */
    return (cmd->verb->exec != NULL) ? cmd->verb->exec(s, cmd) : SERVOCTL_EXIT_USAGE;
}

/* The commands to execute into plan: v's own, or the lines of the script it names. 0, or 2 after
 * a message on err. */
static int servoctl_plan(const servoctl_verb_t *v, int32_t argc, char *const argv[], const servoctl_env_t *env,
                         servoctl_plan_t *plan)
{
    servoctl_cmd_t c;
    if (!servoctl_parse_args(v, argc, argv, 0, &c, env->err)) {
        return SERVOCTL_EXIT_USAGE;
    }
    bool ok = true;
    if (v->exec == NULL) { /* script */
        plan->is_script = true;
        const bool from_in = strcmp(c.file, "-") == 0;
        FILE *f = from_in ? env->in : fopen(c.file, "r");
        if (f == NULL) {
            fprintf(env->err, "servoctl: cannot read %s: %s\n", c.file, strerror(errno));
            return SERVOCTL_EXIT_USAGE;
        }
        ok = servoctl_parse_script(f, from_in ? "stdin" : c.file, plan, env->err);
        if (!from_in) {
            fclose(f);
        }
    } else {
        ok = servoctl_plan_push(plan, &c);
    }
    return ok ? SERVOCTL_EXIT_OK : SERVOCTL_EXIT_USAGE;
}

/* Connect, execute the plan until a command fails, disconnect: the exit status. */
static int servoctl_run(const servoctl_options_t *o, const servoctl_plan_t *plan, const servoctl_env_t *env)
{
    servoctl_io_t io = {0};
    int rc = env->connect(env->ctx, o->iface, (uint16_t)o->node, &io, env->err);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    servoctl_session_t s = {&io, env, o->iface, (uint16_t)o->node, (int64_t)(o->timeout_s * 1e6), plan->is_script, 0, 0};
    s.next_keepalive_us = servoctl_now(&s); /* a script feeds the watchdog from its start */
    for (int32_t k = 0; k < plan->count && rc == SERVOCTL_EXIT_OK; ++k) {
        rc = servoctl_exec(&s, &plan->cmds[k]);
    }
    fflush(env->out);
    if (env->disconnect != NULL) {
        env->disconnect(env->ctx);
    }
    return rc;
}

int servoctl_main(int argc, char *const argv[], const servoctl_env_t *env)
{
    servoctl_options_t o = {SERVOCTL_DEFAULT_IFACE, SERVOCTL_DEFAULT_NODE, SERVOCTL_DEFAULT_TIMEOUT_S};
    int rc = SERVOCTL_EXIT_OK;
    const int i = servoctl_parse_options(argc, argv, &o, env, &rc);
    if (i < 0) {
        return rc;
    }
    const servoctl_verb_t *v = servoctl_find_verb(argv[i], false);
    if (v == NULL) {
        return servoctl_usage_error(env->err, "unknown command", argv[i]);
    }
    for (int j = i + 1; j < argc; ++j) {
        if (strcmp(argv[j], "--help") == 0 || strcmp(argv[j], "-h") == 0) {
            servoctl_verb_usage(env->out, v);
            return SERVOCTL_EXIT_OK;
        }
    }
    /* Everything is checked before the bus is touched: a bad number sends nothing. */
    servoctl_plan_t plan = {0};
    rc = servoctl_plan(v, (int32_t)(argc - i - 1), argv + i + 1, env, &plan);
    if (rc == SERVOCTL_EXIT_OK) {
        rc = servoctl_run(&o, &plan, env);
    }
    free(plan.cmds);
    return rc;
}
