/* SPDX-License-Identifier: MIT */
/*
 * Exact instruction counts from QEMU's execution log (`-singlestep -d exec,nochain`: one
 * "Trace N: HOST [CS_BASE/PC/FLAGS/CFLAGS] SYMBOL" line per executed guest instruction), read
 * on stdin. `pil_count NAME=ENTRY_HEX ...` counts every call of each named function from its
 * entry to its return, callees included: a call opens at the instruction at ENTRY, its return
 * is the first instruction at the call site + 2 or + 4 (after a 16-bit BLX or a 32-bit BL:
 * the instruction logged just before the entry). Prints one line per call, in the order they
 * return: "NAME COUNT DEPTH" (DEPTH 0: no other watched call was open).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_FN 8
#define MAX_DEPTH 16

typedef struct {
    int fn;
    unsigned long ret2, ret4;
    unsigned long long count;
} window_t;

int main(int argc, char **argv)
{
    const char *names[MAX_FN];
    unsigned long entry[MAX_FN];
    int n_fn = 0;
    for (int i = 1; i < argc && n_fn < MAX_FN; ++i) {
        const char *eq = strchr(argv[i], '=');
        if (eq == NULL) {
            fprintf(stderr, "usage: pil_count NAME=ENTRY_HEX ...\n");
            return 2;
        }
        static char name_buf[MAX_FN][64];
        snprintf(name_buf[n_fn], sizeof name_buf[n_fn], "%.*s", (int)(eq - argv[i]), argv[i]);
        names[n_fn] = name_buf[n_fn];
        entry[n_fn] = strtoul(eq + 1, NULL, 16) & ~1ul; /* the Thumb bit is not part of the PC */
        ++n_fn;
    }
    window_t st[MAX_DEPTH];
    int depth = 0;
    unsigned long prev = 0;
    unsigned long long lines = 0;
    char line[512];
    while (fgets(line, sizeof line, stdin) != NULL) {
        if (strncmp(line, "Trace ", 6) != 0) {
            continue;
        }
        const char *b = strchr(line, '[');
        const char *s = (b != NULL) ? strchr(b, '/') : NULL;
        if (s == NULL) {
            continue;
        }
        const unsigned long pc = strtoul(s + 1, NULL, 16);
        ++lines;
        /* a return closes its window and any still open inside it */
        for (int d = depth - 1; d >= 0; --d) {
            if (pc == st[d].ret2 || pc == st[d].ret4) {
                for (int e = depth - 1; e >= d; --e) {
                    printf("%s %llu %d\n", names[st[e].fn], st[e].count, e);
                }
                depth = d;
                break;
            }
        }
        for (int f = 0; f < n_fn; ++f) {
            if (pc == entry[f] && depth < MAX_DEPTH) {
                st[depth].fn = f;
                st[depth].ret2 = prev + 2;
                st[depth].ret4 = prev + 4;
                st[depth].count = 0;
                ++depth;
            }
        }
        for (int d = 0; d < depth; ++d) {
            st[d].count += 1;
        }
        prev = pc;
    }
    fprintf(stderr, "pil_count: %llu instructions logged, %d calls left open\n", lines, depth);
    return 0;
}
