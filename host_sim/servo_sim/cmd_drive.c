/* SPDX-License-Identifier: MIT */
/* servo_sim drive: the complete firmware (servo_init, servo_isr, servo_poll) on the host
 * board and a simulated plant, in simulated time fed by a candump log, or (--can) in wall-clock
 * time on a SocketCAN interface (drive_can.c). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "board_host/host_hal.h"
#include "cli.h"
#include "commands.h"
#include "drive_can.h"
#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/servo.h"
#include "sim/disturbance.h"
#include "sim/identify.h"
#include "sim/params_file.h"
#include "sim/plants.h"

#define DRIVE_LINE_MAX 512
#define DRIVE_MAX_GAP_S 3600.0 /* default --max-gap: a longer silence is a broken log, not a pause */
#define DRIVE_MAX_GAP_LIMIT_S 86400.0 /* --max-gap at most a day: each gap is simulated tick by tick */
#define DRIVE_STAMP_TOL_S 0.5e-6 /* half of candump's 1 us: epoch stamps round by up to 0.24 us */

typedef struct {
    double t_s;
    hal_can_frame_t f;
} drive_rx_t;

typedef struct {
    drive_rx_t *v; /* t_s relative to the first line */
    size_t n, cap;
    double t0_s; /* the first line's stamp (candump -l: seconds since the epoch) */
} drive_log_t;

/* Explicit digits, no <ctype.h>: a byte >= 0x80 is a negative char, undefined for tolower. */
static int hexval(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

/* One candump -l line: "(SECONDS) IFACE ID#DATA". Returns NULL or why it is refused. */
static const char *drive_parse_line(const char *line, drive_rx_t *out, char *iface, size_t iface_len)
{
    const char *p = line;
    while (*p == ' ' || *p == '\t') {
        ++p;
    }
    if (*p != '(') {
        return "expected '(' and a timestamp";
    }
    char *end = NULL;
    const double t = strtod(p + 1, &end);
    if (end == p + 1 || *end != ')' || !isfinite(t) || t < 0.0) {
        return "bad timestamp";
    }
    p = end + 1;
    if (*p != ' ') {
        return "expected a space after the timestamp";
    }
    while (*p == ' ') {
        ++p;
    }
    size_t k = 0;
    while (*p != '\0' && *p != ' ' && k + 1 < iface_len) {
        iface[k++] = *p++;
    }
    iface[k] = '\0';
    if (k == 0 || *p != ' ') {
        return "expected an interface name";
    }
    while (*p == ' ') {
        ++p;
    }
    const char *hash = strchr(p, '#');
    if (hash == NULL) {
        return "expected ID#DATA";
    }
    const size_t id_len = (size_t)(hash - p);
    if (id_len == 8) {
        return "extended (29-bit) frame: the drive speaks CAN 2.0A";
    }
    if (id_len != 3) {
        return "identifier must be 3 hex digits";
    }
    uint32_t id = 0;
    for (size_t i = 0; i < 3; ++i) {
        const int h = hexval(p[i]);
        if (h < 0) {
            return "identifier is not hex";
        }
        id = id * 16u + (uint32_t)h;
    }
    if (id > 0x7FFu) {
        return "identifier above 0x7FF";
    }
    const char *d = hash + 1;
    if (*d == 'R' || *d == 'r') {
        return "remote frame: not used by the protocol";
    }
    if (*d == '#') {
        return "CAN FD frame: the drive speaks classic CAN";
    }
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    size_t nbytes = 0;
    while (hexval(d[0]) >= 0) {
        if (hexval(d[1]) < 0) {
            return "odd number of data hex digits";
        }
        if (nbytes >= 8) {
            return "more than 8 data bytes";
        }
        f.data[nbytes++] = (uint16_t)(hexval(d[0]) * 16 + hexval(d[1]));
        d += 2;
    }
    while (*d == ' ' || *d == '\r' || *d == '\n' || *d == '\t') {
        ++d;
    }
    if (*d != '\0') {
        return "unexpected characters after the data";
    }
    f.dlc = (uint16_t)nbytes;
    out->t_s = t;
    out->f = f;
    return NULL;
}

static void drive_log_push(drive_log_t *log, const drive_rx_t *r)
{
    if (log->n == log->cap) {
        log->cap = log->cap ? 2 * log->cap : 256;
        drive_rx_t *v = realloc(log->v, log->cap * sizeof *v);
        if (v == NULL) {
            cli_fail("drive", "out of memory reading the log");
        }
        log->v = v;
    }
    log->v[log->n++] = *r;
}

/* Read every line; malformed ones are reported with their number and skipped. Times are made
 * relative to the first frame. A stamp going backwards or more than max_gap_s after the previous
 * frame makes the whole log bad input: refused (status 2) with its line number. */
static int drive_read_log(FILE *in, drive_log_t *log, char *iface, size_t iface_len, double max_gap_s)
{
    char line[DRIVE_LINE_MAX];
    long lineno = 0;
    long lineno_last = 0;
    int bad = 0;
    double t_last = 0.0;
    /* fgets writes a NUL at the buffer's end only when a line fills it. Not strlen: a NUL byte in
     * a long line would hide its length, and its rest would be read as the next line. */
    while ((line[sizeof line - 1] = 'x', fgets(line, sizeof line, in)) != NULL) {
        ++lineno;
        if (line[sizeof line - 1] == '\0' && line[sizeof line - 2] != '\n') {
            fprintf(stderr, "servo_sim drive: line %ld: longer than %d characters, skipped\n", lineno, DRIVE_LINE_MAX - 2);
            int c;
            while ((c = fgetc(in)) != EOF && c != '\n') {
            }
            ++bad;
            continue;
        }
        const char *p = line;
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') {
            ++p;
        }
        if (*p == '\0') {
            continue; /* blank */
        }
        drive_rx_t r;
        char name[64];
        const char *why = drive_parse_line(line, &r, name, sizeof name);
        if (why != NULL) {
            fprintf(stderr, "servo_sim drive: line %ld: %s, skipped\n", lineno, why);
            ++bad;
            continue;
        }
        if (log->n == 0) {
            snprintf(iface, iface_len, "%s", name);
            log->t0_s = r.t_s;
        } else if (r.t_s < t_last) {
            cli_fail("drive", "--log: line %ld: timestamp goes backwards (%.6f s, line %ld has %.6f s); log refused",
                     lineno, r.t_s, lineno_last, t_last);
        } else if (r.t_s - t_last > max_gap_s) {
            cli_fail("drive", "--log: line %ld: %.6f s after line %ld, more than --max-gap %g s; log refused", lineno,
                     r.t_s - t_last, lineno_last, max_gap_s);
        }
        t_last = r.t_s;
        lineno_last = lineno;
        r.t_s -= log->t0_s; /* exact for the first frame: the drive boots with it */
        drive_log_push(log, &r);
    }
    return bad;
}

static void drive_print_frame(FILE *out, double t_s, const char *iface, const hal_can_frame_t *f)
{
    fprintf(out, "(%.6f) %s %03X#", t_s, iface, (unsigned)f->id);
    for (uint16_t i = 0; i < f->dlc && i < 8; ++i) {
        fprintf(out, "%02X", (unsigned)(f->data[i] & 0xFFu));
    }
    fputc('\n', out);
}

static const disturbance_t *g_drive_dist;

static double drive_dist(int32_t k, void *ctx)
{
    (void)ctx;
    return dist_at(g_drive_dist, k);
}

/* Index of the parameter called name in the firmware's table (-1: none). */
static int32_t drive_param_index(const char *name)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        if (strcmp(params_desc(i)->name, name) == 0) {
            return i;
        }
    }
    return -1;
}

/* SET_PARAM of parameter index with value v to node 1 at t = 0, onto log. */
static void drive_push_set(drive_log_t *log, int32_t index, const params_value_t *v)
{
    can_cmd_t c;
    memset(&c, 0, sizeof c);
    c.cmd = CAN_CMD_SET_PARAM;
    c.index = (uint16_t)index;
    c.value = *v;
    drive_rx_t r;
    r.t_s = 0.0;
    can_codec_encode_cmd(1u, &c, &r.f);
    drive_log_push(log, &r);
}

/* --model FILE: the law's model as a host would set it, SET_PARAM frames to node 1 at t = 0
 * (the drive boots DISABLED, where the model may change), into boot. */
static void drive_model_frames(const char *path, drive_log_t *boot)
{
    sim_model_t m;
    char err[256];
    if (ident_model_load(path, &m, err, sizeof err) != 0) {
        cli_fail("drive", "--model: %s", err);
    }
    if (m.na != 2 || m.nb != 2) {
        cli_fail("drive", "--model: %s is ARX(%ld,%ld); the drive takes ARX(2,2) here (--params "
                          "FILE carries any order the drive takes)", path, (long)m.na, (long)m.nb);
    }
    const char *const names[4] = {"a1", "a2", "b1", "b2"};
    const double vals[4] = {m.a[0], m.a[1], m.b[0], m.b[1]};
    for (int j = 0; j < 4; ++j) {
        const int32_t idx = drive_param_index(names[j]);
        if (idx < 0) {
            cli_fail("drive", "--model: the firmware has no parameter '%s'", names[j]);
        }
        params_value_t v;
        v.type = PARAMS_FLOAT;
        v.f = (float)vals[j];
        v.i = 0;
        drive_push_set(boot, idx, &v);
    }
}

/* --params FILE: every parameter of the file as SET_PARAM frames to node 1 at t = 0, in an order
 * the drive takes each of them in from its defaults (params_file_send_order), into boot. The file
 * is checked first as the drive would check it at the plant's rate: a bad one is refused
 * (FILE:LINE: reason, status 2) before anything runs. */
static void drive_params_frames(const char *path, int32_t rate_hz, drive_log_t *boot)
{
    static params_file_t pf;
    static int32_t order[PARAMS_FILE_MAX];
    char err[1024];
    if (params_file_read(path, rate_hz, &pf, err, sizeof err) != 0 ||
        params_file_send_order(&pf, rate_hz, order, err, sizeof err) != 0) {
        cli_fail("drive", "--params: %s", err);
    }
    for (int32_t j = 0; j < pf.count; ++j) {
        params_value_t v;
        (void)params_get(&pf.set, order[j], &v);
        drive_push_set(boot, order[j], &v);
    }
}

/* The boot frames ahead of the log's, whose times are relative to its first frame: they go out
 * at that frame's tick, just before it. */
static void drive_log_prepend(drive_log_t *log, const drive_log_t *boot)
{
    if (boot->n == 0) {
        return;
    }
    drive_log_t out = {NULL, 0, 0, log->t0_s};
    for (size_t i = 0; i < boot->n; ++i) {
        drive_log_push(&out, &boot->v[i]);
    }
    for (size_t i = 0; i < log->n; ++i) {
        drive_log_push(&out, &log->v[i]);
    }
    free(log->v);
    *log = out;
}

/* What one control tick does in either mode; the trace has the same columns in both. */
typedef struct {
    FILE *csv;
    int32_t nominal_hz;
    const char *plant_name;
    int warned;
} drive_tick_t;

static void drive_tick(int64_t k, double t_s, void *ctx)
{
    drive_tick_t *d = ctx;
    const int32_t rate = host_hal_rate_hz() > 0 ? host_hal_rate_hz() : d->nominal_hz;
    if (rate != d->nominal_hz && !d->warned) {
        fprintf(stderr, "servo_sim drive: the firmware runs at %d Hz but the %s plant steps at %d Hz\n", (int)rate,
                d->plant_name, (int)d->nominal_hz);
        d->warned = 1;
    }
    servo_isr();
    servo_status_t st;
    servo_get_status(&st);
    if (d->csv != NULL) {
        fprintf(d->csv, "%lld,%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%d,%u,%u\n", (long long)k, t_s, st.ref_mm, st.pos_mm,
                st.err_mm, st.s_mm, (double)host_hal_command_v(), st.state, (int)st.lag, st.faults, st.flags);
    }
    host_hal_step_plant();
    servo_poll();
}

static void drive_usage(FILE *f)
{
    fprintf(f,
            "usage: servo_sim drive [--plant paper|pmslm] [--log FILE|-] [--csv FILE] [--tail SECONDS]\n"
            "                       [--disturbance none|paper|csv:FILE] [--mm-per-count MM]\n"
            "                       [--model FILE | --params FILE] [--max-gap S] [--axis NAME=VALUE ...]\n"
            "       servo_sim drive --can IFACE [--duration S] [--plant paper|pmslm] [--csv FILE]\n"
            "                       [--disturbance none|paper|csv:FILE] [--mm-per-count MM]\n"
            "                       [--model FILE | --params FILE] [--axis NAME=VALUE ...]\n"
            "Runs the drive firmware on the simulated plant. Reads candump -l lines\n"
            "'(SECONDS) IFACE ID#DATA' (stdin by default), delivers each frame at its time\n"
            "relative to the first frame (the drive boots then; epoch stamps work as they are),\n"
            "prints every frame the drive sends in the same format on stdout, on the log's\n"
            "clock, and stops --tail seconds (default 1) after the last frame. Malformed lines\n"
            "are reported on stderr with their line number and skipped; a stamp going backwards\n"
            "or more than --max-gap seconds (default 3600, at most 86400) after the previous\n"
            "frame refuses the log (status 2). --model FILE (as identify --out writes it, ARX(2,2))\n"
            "is sent to node 1 as SET_PARAM frames of a1, a2, b1, b2 at t = 0. --params FILE (name =\n"
            "value lines, as commission --out writes them; any model order the drive takes) is sent\n"
            "the same way, every parameter of the file, in an order the drive accepts each frame in\n"
            "from its defaults; the file is checked first as the drive checks it (a bad one: FILE:LINE:\n"
            "reason, status 2, nothing run).\n"
            "--can IFACE runs the drive on a SocketCAN interface instead (not with --log,\n"
            "--tail or --max-gap): the control tick paced in wall-clock time, a kernel\n"
            "acceptance filter for the drive's node, error frames reported on stderr (bus-off\n"
            "sets the heartbeat's BUS_OFF flag). It stops after --duration S seconds, or at\n"
            "SIGINT/SIGTERM, and prints one summary line on stderr:\n"
            "  drive: ticks=N overruns=N late_max_us=X late_rms_us=X rx=N tx=N tx_dropped=N\n"
            "         bus_off=0|1 rx_dropped=N err_frames=N stop=duration|sigint|sigterm|error\n"
            "(one line; 'drive: ready iface=IFACE node=N rate_hz=N period_us=X' before the first\n"
            "tick). Status 0 when stopped by --duration or a signal, 1 when the socket fails,\n"
            "2 for bad options, a missing interface or a kernel without SocketCAN.\n");
}

static FILE *drive_csv_open(const char *csv_path)
{
    if (csv_path == NULL) {
        return NULL;
    }
    FILE *csv = fopen(csv_path, "w");
    if (csv == NULL) {
        cli_fail("drive", "--csv: cannot write '%s'", csv_path);
    }
    fprintf(csv, "k,t_s,r_mm,y_mm,e_mm,s,u,state,lag,faults,flags\n");
    return csv;
}

/* --can: the socket is opened first, so a missing interface is refused before any file is made. */
static int drive_on_can(const char *iface, double duration_s, plant_t *plant, const char *plant_name,
                        disturbance_t *dist, drive_log_t *boot_log, const char *csv_path, double mm_per_count)
{
    const int32_t nominal = (int32_t)lround(1.0 / plant->ts_s);
    if (duration_s * (double)nominal > (double)(INT32_MAX - 1)) {
        cli_fail("drive", "--duration: %.0f s is more than the %.0f s the tick counter holds", duration_s,
                 (double)(INT32_MAX - 1) / (double)nominal);
    }
    drive_log_t boot = *boot_log;
    drive_can_open(iface);
    drive_tick_t d = {drive_csv_open(csv_path), nominal, plant_name, 0};

    host_hal_reset(plant, 0.0, mm_per_count, nominal);
    g_drive_dist = dist;
    host_hal_set_disturbance(drive_dist, NULL);
    servo_init();
    static hal_can_frame_t boot_frames[PARAMS_FILE_MAX];
    size_t n_boot = 0;
    for (size_t i = 0; i < boot.n && n_boot < sizeof boot_frames / sizeof boot_frames[0]; ++i) {
        boot_frames[n_boot++] = boot.v[i].f;
    }
    drive_can_opts_t o;
    memset(&o, 0, sizeof o);
    o.rate_hz = nominal;
    o.ticks = duration_s > 0.0 ? (int64_t)llround(duration_s * (double)nominal) : 0;
    if (duration_s > 0.0 && o.ticks < 1) {
        o.ticks = 1; /* a positive duration shorter than one period still runs one tick */
    }
    o.boot_frames = boot_frames;
    o.n_boot = n_boot;
    o.tick = drive_tick;
    o.ctx = &d;
    const int status = drive_can_run(&o);
    if (d.csv != NULL) {
        fclose(d.csv);
    }
    free(boot.v);
    dist_free(dist);
    return status;
}

int cmd_drive(int argc, char **argv)
{
    const char *plant_name = "paper";
    const char *log_path = "-";
    const char *csv_path = NULL;
    const char *dist_spec = "none";
    const char *model_path = NULL;
    const char *params_path = NULL;
    double tail_s = 1.0;
    double max_gap_s = DRIVE_MAX_GAP_S;
    double mm_per_count = 0.005;
    const char *can_iface = NULL;
    double duration_s = 0.0; /* 0: until a signal */
    int log_given = 0, tail_given = 0, max_gap_given = 0, duration_given = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--plant") == 0) {
            plant_name = cli_value("drive", argc, argv, &i);
        } else if (strcmp(a, "--log") == 0) {
            log_path = cli_value("drive", argc, argv, &i);
            log_given = 1;
        } else if (strcmp(a, "--can") == 0) {
            can_iface = cli_value("drive", argc, argv, &i);
        } else if (strcmp(a, "--duration") == 0) {
            duration_s = cli_double("drive", a, cli_value("drive", argc, argv, &i));
            if (!(duration_s > 0.0)) {
                cli_fail("drive", "--duration must be > 0 s");
            }
            duration_given = 1;
        } else if (strcmp(a, "--csv") == 0) {
            csv_path = cli_value("drive", argc, argv, &i);
        } else if (strcmp(a, "--disturbance") == 0) {
            dist_spec = cli_value("drive", argc, argv, &i);
        } else if (strcmp(a, "--axis") == 0) {
            cli_axis("drive", cli_value("drive", argc, argv, &i));
        } else if (strcmp(a, "--model") == 0) {
            model_path = cli_value("drive", argc, argv, &i);
        } else if (strcmp(a, "--params") == 0) {
            params_path = cli_value("drive", argc, argv, &i);
        } else if (strcmp(a, "--tail") == 0) {
            tail_s = cli_double("drive", a, cli_value("drive", argc, argv, &i));
            if (tail_s < 0.0 || tail_s > 3600.0) {
                cli_fail("drive", "--tail must be within 0..3600 s");
            }
            tail_given = 1;
        } else if (strcmp(a, "--max-gap") == 0) {
            max_gap_s = cli_double("drive", a, cli_value("drive", argc, argv, &i));
            if (!(max_gap_s > 0.0 && max_gap_s <= DRIVE_MAX_GAP_LIMIT_S)) {
                cli_fail("drive", "--max-gap must be within (0, %g] s", DRIVE_MAX_GAP_LIMIT_S);
            }
            max_gap_given = 1;
        } else if (strcmp(a, "--mm-per-count") == 0) {
            mm_per_count = cli_double("drive", a, cli_value("drive", argc, argv, &i));
            if (!(mm_per_count > 0.0)) {
                cli_fail("drive", "--mm-per-count must be > 0");
            }
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            drive_usage(stdout);
            return 0;
        } else {
            drive_usage(stderr);
            cli_fail("drive", "unknown option '%s'", a);
        }
    }
    if (can_iface != NULL && (log_given || tail_given || max_gap_given)) {
        cli_fail("drive", "--can replaces --log (and its --tail, --max-gap): give one of them");
    }
    if (model_path != NULL && params_path != NULL) {
        cli_fail("drive", "--model and --params: the parameter file carries the model; give one of them");
    }
    if (can_iface == NULL && duration_given) {
        cli_fail("drive", "--duration applies to --can (a log ends --tail seconds after its last frame)");
    }
    static plant_t plant;
    if (sim_plant_open(plant_name, &plant) != 0) {
        cli_fail("drive", "--plant: unknown plant '%s' (known: %s)", plant_name, sim_plant_names());
    }
    /* The frames a host sends at boot, checked before anything else runs. */
    drive_log_t boot = {NULL, 0, 0, 0.0};
    if (model_path != NULL) {
        drive_model_frames(model_path, &boot);
    }
    if (params_path != NULL) {
        drive_params_frames(params_path, (int32_t)lround(1.0 / plant.ts_s), &boot);
    }
    disturbance_t dist;
    char err[256];
    if (dist_parse(dist_spec, 400, &dist, err, sizeof err) != 0) {
        cli_fail("drive", "--disturbance: %s", err);
    }
    if (can_iface != NULL) {
        return drive_on_can(can_iface, duration_s, &plant, plant_name, &dist, &boot, csv_path, mm_per_count);
    }
    FILE *in = stdin;
    if (strcmp(log_path, "-") != 0) {
        in = fopen(log_path, "r");
        if (in == NULL) {
            cli_fail("drive", "--log: cannot open '%s'", log_path);
        }
    }
    drive_log_t log = {NULL, 0, 0, 0.0};
    char iface[64] = "can0";
    (void)drive_read_log(in, &log, iface, sizeof iface, max_gap_s);
    if (in != stdin) {
        fclose(in);
    }
    drive_log_prepend(&log, &boot);
    free(boot.v);
    const double t_end = ((log.n > 0) ? log.v[log.n - 1].t_s : 0.0) + tail_s;
    const int32_t nominal = (int32_t)lround(1.0 / plant.ts_s);
    if (t_end * (double)nominal > (double)(INT32_MAX - 1)) {
        cli_fail("drive", "--log: spans %.0f s, more than the %.0f s the tick counter holds", t_end,
                 (double)(INT32_MAX - 1) / (double)nominal);
    }
    drive_tick_t d = {drive_csv_open(csv_path), nominal, plant_name, 0};
    FILE *csv = d.csv;

    host_hal_reset(&plant, 0.0, mm_per_count, nominal);
    g_drive_dist = &dist;
    host_hal_set_disturbance(drive_dist, NULL);
    servo_init();
    size_t next = 0;
    for (int64_t k = 0;; ++k) {
        const double t = (double)k / (double)nominal;
        if (t > t_end + 1e-9 || k > INT32_MAX - 1) {
            break;
        }
        while (next < log.n && log.v[next].t_s <= t + DRIVE_STAMP_TOL_S) {
            (void)host_hal_can_inject(&log.v[next].f); /* the acceptance filter applies */
            ++next;
        }
        drive_tick(k, t, &d);
        hal_can_frame_t f;
        while (host_hal_can_take(&f)) {
            drive_print_frame(stdout, t + log.t0_s, iface, &f);
        }
    }
    if (csv != NULL) {
        fclose(csv);
    }
    free(log.v);
    dist_free(&dist);
    return 0;
}
