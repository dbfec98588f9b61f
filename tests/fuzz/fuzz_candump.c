/* SPDX-License-Identifier: MIT */
/*
 * Fuzz target: the candump-log reader of servo_sim drive (drive_read_log and drive_parse_line in
 * host_sim/servo_sim/cmd_drive.c). The file is included here so its static functions are
 * reachable without changing it; cli_fail (the reader's "log refused", which exits with status 2)
 * is replaced in this translation unit by a longjmp back to the harness, and the reader's stderr
 * messages go to /dev/null.
 *
 *   byte 0: --max-gap: 0 the default 3600 s, else byte 0 / 16 s
 *   then the log's text.
 *
 * Checked (abort() on a violation): no crash, leak or UB; an accepted log has frames with an 11-bit
 * ID, DLC 0..8 and data bytes 0..255, times relative to the first frame (the first 0), never going
 * backwards and no gap above --max-gap, an interface name when it has frames, no more malformed
 * lines than lines; every frame printed as the drive prints its own (drive_print_frame) parses
 * back to the same frame.
 */
#define _GNU_SOURCE /* fmemopen, open_memstream */
#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>

static FILE *g_fuzz_null;
static jmp_buf g_fuzz_refused;
static int g_fuzz_refusals;

/* The reader's diagnostics (several per input) go nowhere. */
#undef stderr
#define stderr g_fuzz_null

#define cli_fail fuzz_cli_fail
#include "cmd_drive.c"
#undef cli_fail

void fuzz_cli_fail(const char *cmd, const char *fmt, ...)
{
    (void)cmd;
    va_list ap;
    va_start(ap, fmt);
    vfprintf(g_fuzz_null, fmt, ap);
    va_end(ap);
    ++g_fuzz_refusals;
    longjmp(g_fuzz_refused, 1);
}

#undef stderr
#define FUZZ_CHECK(cond, ...)                                                  \
    do {                                                                       \
        if (!(cond)) {                                                         \
            fprintf(stderr, "fuzz_candump: invariant failed: %s: ", #cond);    \
            fprintf(stderr, __VA_ARGS__);                                      \
            fprintf(stderr, "\n");                                             \
            abort();                                                           \
        }                                                                      \
    } while (0)

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    g_fuzz_null = fopen("/dev/null", "w");
    return g_fuzz_null == NULL;
}

static drive_log_t g_log; /* static: intact across the longjmp */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 2) {
        return 0;
    }
    const double max_gap = data[0] == 0 ? DRIVE_MAX_GAP_S : (double)data[0] / 16.0;
    FILE *in = fmemopen((void *)(data + 1), size - 1, "r");
    if (in == NULL) {
        return 0;
    }
    size_t lines = 1;
    for (size_t i = 1; i < size; ++i) {
        lines += data[i] == '\n';
    }
    memset(&g_log, 0, sizeof g_log);
    char iface[64] = "";
    if (setjmp(g_fuzz_refused) == 0) {
        const int bad = drive_read_log(in, &g_log, iface, sizeof iface, max_gap);
        FUZZ_CHECK(bad >= 0 && (size_t)bad + g_log.n <= lines, "%d malformed and %zu frames from %zu lines", bad,
                   g_log.n, lines);
        FUZZ_CHECK(g_log.n == 0 || iface[0] != '\0', "frames without an interface");
        double t_prev = 0.0;
        for (size_t i = 0; i < g_log.n; ++i) {
            const drive_rx_t *r = &g_log.v[i];
            FUZZ_CHECK(r->f.id <= 0x7FFu && r->f.dlc <= 8u, "frame %zu: id 0x%X dlc %u", i, (unsigned)r->f.id,
                       (unsigned)r->f.dlc);
            for (int k = 0; k < 8; ++k) {
                FUZZ_CHECK(r->f.data[k] <= 0xFFu && (k < (int)r->f.dlc || r->f.data[k] == 0u), "frame %zu byte %d", i,
                           k);
            }
            FUZZ_CHECK(isfinite(r->t_s) && (i > 0 || r->t_s == 0.0), "frame %zu at %g s", i, r->t_s);
            /* Relative times are differences of the stamps: allow their rounding. */
            const double tol = 1e-9 * (fabs(g_log.t0_s) + fabs(r->t_s) + 1.0);
            FUZZ_CHECK(r->t_s >= t_prev - tol && r->t_s - t_prev <= max_gap + tol, "frame %zu: %.9f s after %.9f s", i,
                       r->t_s, t_prev);
            t_prev = r->t_s;

            char *text = NULL;
            size_t text_len = 0;
            FILE *out = open_memstream(&text, &text_len);
            FUZZ_CHECK(out != NULL, "open_memstream");
            drive_print_frame(out, r->t_s, iface, &r->f);
            fclose(out);
            drive_rx_t back;
            char name[64];
            const char *why = drive_parse_line(text, &back, name, sizeof name);
            FUZZ_CHECK(why == NULL, "frame %zu printed as '%s' does not parse back: %s", i, text, why);
            FUZZ_CHECK(back.f.id == r->f.id && back.f.dlc == r->f.dlc &&
                           memcmp(back.f.data, r->f.data, sizeof back.f.data) == 0 && strcmp(name, iface) == 0,
                       "frame %zu printed as '%s' parses back differently", i, text);
            free(text);
        }
    }
    fclose(in);
    free(g_log.v);
    g_log.v = NULL;
    return 0;
}
