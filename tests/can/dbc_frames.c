/* SPDX-License-Identifier: MIT */
/*
 * dbc_frames: frames of every message of the protocol, encoded by the drive's own codec
 * (can_codec_encode_*), one JSON object per line, for tests/can/check_dbc.py to decode through
 * servo.dbc with an independent reader (canmatrix). It knows nothing of the DBC: the expected
 * values are the values given to the codec.
 *
 *   {"kind":"message","cmd":0,"name":"HEARTBEAT","dir":"to_host"}     the codec's table
 *   {"kind":"frame","name":...,"id":32,"dlc":8,"data":"0305...","signals":{...}}
 *
 * Each signal's expectation is {"int":N} (exact), {"f32":"0x3f4ccccd"} (the IEEE-754 bits the
 * codec was given) or {"scaled":X,"step":S} (the value the host asked for; the codec rounds it
 * to a multiple of S, so the decoded value is within S/2).
 *
 *   {"kind":"span","name":...,"id":32,"signal":"faults","mask":"0000ffff00000000"}
 *
 * the bits the codec writes for one field: the frame with that field all ones (NaN bits for an
 * f32, the largest raw value for a scaled one) XOR the frame with it zero, every other field
 * zero. The signal's start bit and length in the DBC must cover exactly these bits.
 */
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/servo.h"

#define RHO_STEP 1.0e-4   /* the codec's SET_GAINS scales */
#define GAIN_STEP 1.0e-6

static int g_first; /* first signal of the current frame */

static uint32_t f32_bits(float x)
{
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static void frame_begin(const hal_can_frame_t *f)
{
    const can_codec_msg_t *m = can_codec_find(f->id & CAN_CODEC_CMD_MASK);
    printf("{\"kind\":\"frame\",\"name\":\"%s\",\"id\":%" PRIu32 ",\"dlc\":%u,\"data\":\"",
           m != NULL ? m->name : "?", f->id, (unsigned)f->dlc);
    for (unsigned i = 0; i < f->dlc && i < 8u; ++i) {
        printf("%02x", (unsigned)(f->data[i] & 0xFFu));
    }
    printf("\",\"signals\":{");
    g_first = 1;
}

static void sep(const char *name)
{
    printf("%s\"%s\":", g_first ? "" : ",", name);
    g_first = 0;
}

static void sig_int(const char *name, int64_t v)
{
    sep(name);
    printf("{\"int\":%" PRId64 "}", v);
}

static void sig_f32(const char *name, float v)
{
    sep(name);
    printf("{\"f32\":\"0x%08" PRIx32 "\"}", f32_bits(v));
}

static void sig_scaled(const char *name, float v, double step)
{
    sep(name);
    printf("{\"scaled\":%.17g,\"step\":%.17g}", (double)v, step);
}

static void frame_end(void)
{
    printf("}}\n");
}

static void heartbeat(uint16_t state, uint16_t flags, uint16_t faults, uint32_t tick)
{
    const can_heartbeat_t hb = {state, flags, faults, tick};
    hal_can_frame_t f;
    can_codec_encode_heartbeat(1u, &hb, &f);
    frame_begin(&f);
    sig_int("state", state);
    sig_int("flags", flags);
    sig_int("faults", faults);
    sig_int("tick", tick);
    frame_end();
}

static void reply(uint16_t cmd, uint16_t reason, uint16_t detail, uint16_t state)
{
    const can_reply_t r = {cmd, reason, detail, state};
    hal_can_frame_t f;
    can_codec_encode_reply(1u, &r, &f);
    frame_begin(&f);
    sig_int("cmd", cmd);
    sig_int("reason", reason);
    sig_int("detail", detail);
    sig_int("state", state);
    frame_end();
}

/* The value signals of SET_PARAM / PARAM_VALUE: only the one of the type applies. */
static void value_sigs(uint16_t index, const params_value_t *v)
{
    sig_int("index", index);
    sig_int("type", (int64_t)v->type);
    if (v->type == PARAMS_FLOAT) {
        sig_f32("value_f32", v->f);
    } else {
        sig_int("value_i32", v->i);
    }
}

static void param_value_f32(uint16_t index, float x)
{
    params_value_t v;
    memset(&v, 0, sizeof v);
    v.type = PARAMS_FLOAT;
    v.f = x;
    hal_can_frame_t f;
    can_codec_encode_param_value(1u, index, &v, &f);
    frame_begin(&f);
    value_sigs(index, &v);
    frame_end();
}

static void param_value_i32(uint16_t index, int32_t x)
{
    params_value_t v;
    memset(&v, 0, sizeof v);
    v.type = PARAMS_INT;
    v.i = x;
    hal_can_frame_t f;
    can_codec_encode_param_value(1u, index, &v, &f);
    frame_begin(&f);
    value_sigs(index, &v);
    frame_end();
}

static void f32_pair(uint16_t cmd, const char *na, float a, const char *nb, float b)
{
    hal_can_frame_t f;
    can_codec_encode_f32_pair(1u, cmd, a, b, &f);
    frame_begin(&f);
    sig_f32(na, a);
    sig_f32(nb, b);
    frame_end();
}

static void upload_info(uint16_t blksize, uint16_t end, uint32_t words, uint32_t crc)
{
    const can_upload_info_t in = {blksize, end, words, crc};
    hal_can_frame_t f;
    can_codec_encode_upload_info(1u, &in, &f);
    frame_begin(&f);
    sig_int("blksize", blksize);
    sig_int("end", end);
    sig_int("words", words);
    sig_int("crc", crc);
    frame_end();
}

static void upload_seg(uint16_t seq, uint16_t last, uint16_t d0)
{
    can_upload_seg_t sg;
    memset(&sg, 0, sizeof sg);
    sg.seq = seq;
    sg.last = last;
    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        sg.data[i] = (uint16_t)((d0 + 37u * (unsigned)i) & 0xFFu);
    }
    hal_can_frame_t f;
    can_codec_encode_upload_seg(1u, &sg, &f);
    frame_begin(&f);
    sig_int("seq", seq);
    sig_int("last", last);
    static const char *const names[CAN_UPLOAD_SEG_BYTES] = {"data0", "data1", "data2", "data3",
                                                           "data4", "data5", "data6"};
    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        sig_int(names[i], sg.data[i]);
    }
    frame_end();
}

static float ones_f32(void)
{
    const uint32_t b = 0xFFFFFFFFu;
    float x;
    memcpy(&x, &b, sizeof x);
    return x;
}

static void span(const char *sig, const hal_can_frame_t *ones, const hal_can_frame_t *zero)
{
    const can_codec_msg_t *m = can_codec_find(ones->id & CAN_CODEC_CMD_MASK);
    printf("{\"kind\":\"span\",\"name\":\"%s\",\"id\":%" PRIu32 ",\"signal\":\"%s\",\"mask\":\"",
           m != NULL ? m->name : "?", ones->id, sig);
    for (unsigned i = 0; i < 8u; ++i) {
        printf("%02x", (unsigned)((ones->data[i] ^ zero->data[i]) & 0xFFu));
    }
    printf("\"}\n");
}

static void spans_drive(void)
{
    hal_can_frame_t fz, fo;
    const can_heartbeat_t hz = {0u, 0u, 0u, 0u};
    can_codec_encode_heartbeat(1u, &hz, &fz);
#define SPAN_HB(field, val)                                                                        \
    do {                                                                                           \
        can_heartbeat_t o = hz;                                                                    \
        o.field = (val);                                                                           \
        can_codec_encode_heartbeat(1u, &o, &fo);                                                   \
        span(#field, &fo, &fz);                                                                    \
    } while (0)
    SPAN_HB(state, 0xFFFFu);
    SPAN_HB(flags, 0xFFFFu);
    SPAN_HB(faults, 0xFFFFu);
    SPAN_HB(tick, 0xFFFFFFFFu);
#undef SPAN_HB
    const can_reply_t rz = {0u, 0u, 0u, 0u};
    can_codec_encode_reply(1u, &rz, &fz);
#define SPAN_RP(field)                                                                             \
    do {                                                                                           \
        can_reply_t o = rz;                                                                        \
        o.field = 0xFFFFu;                                                                         \
        can_codec_encode_reply(1u, &o, &fo);                                                       \
        span(#field, &fo, &fz);                                                                    \
    } while (0)
    SPAN_RP(cmd);
    SPAN_RP(reason);
    SPAN_RP(detail);
    SPAN_RP(state);
#undef SPAN_RP
    params_value_t vz, vo;
    memset(&vz, 0, sizeof vz);
    vz.type = PARAMS_FLOAT;
    can_codec_encode_param_value(1u, 0u, &vz, &fz);
    can_codec_encode_param_value(1u, 0xFFFFu, &vz, &fo);
    span("index", &fo, &fz);
    vo = vz;
    vo.type = (params_type_t)0xFF; /* the field's bits; no such type */
    can_codec_encode_param_value(1u, 0u, &vo, &fo);
    span("type", &fo, &fz);
    vo = vz;
    vo.f = ones_f32();
    can_codec_encode_param_value(1u, 0u, &vo, &fo);
    span("value_f32", &fo, &fz);
    vo = vz;
    vo.type = PARAMS_INT;
    can_codec_encode_param_value(1u, 0u, &vo, &fz);
    vo.i = -1;
    can_codec_encode_param_value(1u, 0u, &vo, &fo);
    span("value_i32", &fo, &fz);
    static const struct {
        uint16_t cmd;
        const char *a, *b;
    } pairs[] = {{CAN_CMD_TELEM_POS, "pos_mm", "err_mm"},
                 {CAN_CMD_TELEM_CTRL, "s_mm", "cmd_v"},
                 {CAN_CMD_TELEM_BAND, "band_mm", "meter_band_mm"},
                 {CAN_CMD_TELEM_METER, "delta_mm", "mid_mm"}};
    for (size_t i = 0; i < sizeof pairs / sizeof pairs[0]; ++i) {
        can_codec_encode_f32_pair(1u, pairs[i].cmd, 0.0f, 0.0f, &fz);
        can_codec_encode_f32_pair(1u, pairs[i].cmd, ones_f32(), 0.0f, &fo);
        span(pairs[i].a, &fo, &fz);
        can_codec_encode_f32_pair(1u, pairs[i].cmd, 0.0f, ones_f32(), &fo);
        span(pairs[i].b, &fo, &fz);
    }
    const can_upload_info_t iz = {0u, 0u, 0u, 0u};
    can_upload_info_t io;
    can_codec_encode_upload_info(1u, &iz, &fz);
#define SPAN_UI(field, val)                                                                        \
    do {                                                                                           \
        io = iz;                                                                                   \
        io.field = (val);                                                                          \
        can_codec_encode_upload_info(1u, &io, &fo);                                                \
        span(#field, &fo, &fz);                                                                    \
    } while (0)
    SPAN_UI(blksize, 0xFFFFu);
    SPAN_UI(end, 0xFFFFu);
    SPAN_UI(words, 0xFFFFFFFFu);
    SPAN_UI(crc, 0xFFFFFFFFu);
#undef SPAN_UI
    can_upload_seg_t sz, so;
    memset(&sz, 0, sizeof sz);
    can_codec_encode_upload_seg(1u, &sz, &fz);
    so = sz;
    so.seq = 0xFFFFu;
    can_codec_encode_upload_seg(1u, &so, &fo);
    span("seq", &fo, &fz);
    so = sz;
    so.last = 0xFFFFu;
    can_codec_encode_upload_seg(1u, &so, &fo);
    span("last", &fo, &fz);
    static const char *const dn[CAN_UPLOAD_SEG_BYTES] = {"data0", "data1", "data2", "data3", "data4", "data5", "data6"};
    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        so = sz;
        so.data[i] = 0xFFFFu;
        can_codec_encode_upload_seg(1u, &so, &fo);
        span(dn[i], &fo, &fz);
    }
}

static can_cmd_t cmd_of(uint16_t id)
{
    can_cmd_t c;
    memset(&c, 0, sizeof c);
    c.cmd = id;
    c.value.type = PARAMS_FLOAT;
    return c;
}

/* A host -> drive command through can_codec_encode_cmd, with its expected signals. */
static void command(const can_cmd_t *c)
{
    hal_can_frame_t f;
    can_codec_encode_cmd(1u, c, &f);
    frame_begin(&f);
    switch (c->cmd) {
    case CAN_CMD_SET_MODE:
        sig_int("mode", c->mode);
        break;
    case CAN_CMD_MOVE_TO:
        sig_f32("target_mm", c->f0);
        break;
    case CAN_CMD_SET_TRACKING:
        sig_f32("amp_mm", c->f0);
        sig_f32("freq_hz", c->f1);
        break;
    case CAN_CMD_SET_TRACKING_OFFSET:
        sig_f32("offset_mm", c->f0);
        break;
    case CAN_CMD_SET_GAINS:
        sig_scaled("rho", c->rho, RHO_STEP);
        sig_scaled("eps_mm", c->eps_mm, GAIN_STEP);
        sig_scaled("delta_mm", c->delta_mm, GAIN_STEP);
        break;
    case CAN_CMD_GET_PARAM:
        sig_int("index", c->index);
        break;
    case CAN_CMD_SET_PARAM:
        value_sigs(c->index, &c->value);
        break;
    case CAN_CMD_RESTORE:
        sig_int("source", c->source);
        break;
    case CAN_CMD_REC_ARM:
        sig_int("trigger", c->rec.trigger);
        sig_int("sel", c->rec.sel);
        sig_int("pre_pct", c->rec.pre_pct);
        sig_int("decimation", c->rec.decimation);
        sig_f32("level", c->rec.level);
        break;
    case CAN_CMD_EXCITE_CFG:
        sig_f32("window_mm", c->f0);
        sig_f32("fe_max_mm", c->f1);
        break;
    case CAN_CMD_EXCITE:
        sig_f32("amp_v", c->ex.amp_v);
        sig_int("bit_ticks", c->ex.bit_ticks);
        sig_int("bits", c->ex.bits);
        break;
    case CAN_CMD_UPLOAD:
        sig_int("cs", c->up.cs);
        sig_int("object", c->up.object);
        sig_int("blksize", c->up.blksize);
        sig_int("ackseq", c->up.ackseq);
        sig_int("block", c->up.block);
        sig_int("reason", c->up.reason);
        break;
    default:
        break; /* no fields */
    }
    frame_end();
}

static void spans_commands(void)
{
    hal_can_frame_t fz, fo;
    can_cmd_t z, o;
#define SPAN_CMD(id, field, val, name)                                                             \
    do {                                                                                           \
        z = cmd_of(id);                                                                            \
        can_codec_encode_cmd(1u, &z, &fz);                                                         \
        o = z;                                                                                     \
        o.field = (val);                                                                           \
        can_codec_encode_cmd(1u, &o, &fo);                                                         \
        span(name, &fo, &fz);                                                                      \
    } while (0)
    SPAN_CMD(CAN_CMD_SET_MODE, mode, 0xFFFFu, "mode");
    SPAN_CMD(CAN_CMD_MOVE_TO, f0, ones_f32(), "target_mm");
    SPAN_CMD(CAN_CMD_SET_TRACKING, f0, ones_f32(), "amp_mm");
    SPAN_CMD(CAN_CMD_SET_TRACKING, f1, ones_f32(), "freq_hz");
    SPAN_CMD(CAN_CMD_SET_TRACKING_OFFSET, f0, ones_f32(), "offset_mm");
    SPAN_CMD(CAN_CMD_SET_GAINS, rho, 1.0e9f, "rho"); /* clamped to the largest raw value */
    SPAN_CMD(CAN_CMD_SET_GAINS, eps_mm, 1.0e9f, "eps_mm");
    SPAN_CMD(CAN_CMD_SET_GAINS, delta_mm, 1.0e9f, "delta_mm");
    SPAN_CMD(CAN_CMD_GET_PARAM, index, 0xFFFFu, "index");
    SPAN_CMD(CAN_CMD_SET_PARAM, index, 0xFFFFu, "index");
    SPAN_CMD(CAN_CMD_SET_PARAM, value.type, (params_type_t)0xFF, "type");
    SPAN_CMD(CAN_CMD_SET_PARAM, value.f, ones_f32(), "value_f32");
    SPAN_CMD(CAN_CMD_RESTORE, source, 0xFFFFu, "source");
    SPAN_CMD(CAN_CMD_UPLOAD, up.cs, 0xFFFFu, "cs");
    SPAN_CMD(CAN_CMD_UPLOAD, up.object, 0xFFFFu, "object");
    SPAN_CMD(CAN_CMD_UPLOAD, up.blksize, 0xFFFFu, "blksize");
    SPAN_CMD(CAN_CMD_UPLOAD, up.ackseq, 0xFFFFu, "ackseq");
    SPAN_CMD(CAN_CMD_UPLOAD, up.block, 0xFFFFu, "block");
    SPAN_CMD(CAN_CMD_UPLOAD, up.reason, 0xFFFFu, "reason");
    SPAN_CMD(CAN_CMD_REC_ARM, rec.trigger, 0xFFFFu, "trigger");
    SPAN_CMD(CAN_CMD_REC_ARM, rec.sel, 0xFFFFu, "sel");
    SPAN_CMD(CAN_CMD_REC_ARM, rec.pre_pct, 0xFFFFu, "pre_pct");
    SPAN_CMD(CAN_CMD_REC_ARM, rec.decimation, 0xFFFFu, "decimation");
    SPAN_CMD(CAN_CMD_REC_ARM, rec.level, ones_f32(), "level");
    SPAN_CMD(CAN_CMD_EXCITE_CFG, f0, ones_f32(), "window_mm");
    SPAN_CMD(CAN_CMD_EXCITE_CFG, f1, ones_f32(), "fe_max_mm");
    SPAN_CMD(CAN_CMD_EXCITE, ex.amp_v, ones_f32(), "amp_v");
    SPAN_CMD(CAN_CMD_EXCITE, ex.bit_ticks, 0xFFFFu, "bit_ticks");
    SPAN_CMD(CAN_CMD_EXCITE, ex.bits, 0xFFFFu, "bits");
#undef SPAN_CMD
    z = cmd_of(CAN_CMD_SET_PARAM);
    z.value.type = PARAMS_INT;
    can_codec_encode_cmd(1u, &z, &fz);
    o = z;
    o.value.i = -1;
    can_codec_encode_cmd(1u, &o, &fo);
    span("value_i32", &fo, &fz);
}

int main(void)
{
    int32_t n = 0;
    const can_codec_msg_t *msgs = can_codec_messages(&n);
    for (int32_t i = 0; i < n; ++i) {
        printf("{\"kind\":\"message\",\"cmd\":%u,\"name\":\"%s\",\"dir\":\"%s\"}\n", (unsigned)msgs[i].cmd,
               msgs[i].name, msgs[i].dir == CAN_DIR_TO_HOST ? "to_host" : "to_drive");
    }

    /* Drive -> host. Values fill their fields with uneven bit patterns, so that a signal read
     * from a shifted start bit or with another length decodes to something else. */
    heartbeat(SERVO_STATE_TRACKING, 0xA5u, 0x8421u, 0x89ABCDEFu);
    heartbeat(SERVO_STATE_FAULT, 0xFFu, 0xFFFFu, 0xFFFFFFFFu);
    heartbeat(SERVO_STATE_DISABLED, 0x5Au, 0x0001u, 1u);
    reply(CAN_CMD_SET_TRACKING, SERVO_E_NOT_INTEGER_N, 0x0203u, SERVO_STATE_HOLD);
    reply(CAN_CMD_SET_PARAM, SERVO_E_TYPE, 0xFEDCu, SERVO_STATE_STOPPING);
    param_value_f32(0x0102u, 0.8f);
    param_value_f32(0x00FFu, -3.0517578e-5f);
    param_value_i32(0x0007u, -123456789);
    param_value_i32(0x8001u, INT32_MIN);
    param_value_i32(0x0003u, INT32_MAX);
    f32_pair(CAN_CMD_TELEM_POS, "pos_mm", 40.0078125f, "err_mm", -0.0031f);
    f32_pair(CAN_CMD_TELEM_CTRL, "s_mm", -1.25e-3f, "cmd_v", 7.3f);
    f32_pair(CAN_CMD_TELEM_BAND, "band_mm", 0.0123f, "meter_band_mm", 1.5e-7f);
    f32_pair(CAN_CMD_TELEM_METER, "delta_mm", 0.0625f, "mid_mm", -12.375f);
    upload_info(127u, 0u, 8190u, 0xCBF43926u);
    upload_info(0x55u, 1u, 0xABCDEFu, 0x80000001u);
    upload_seg(1u, 0u, 0x5Au);
    upload_seg(127u, 1u, 0xA5u);

    /* Host -> drive: every command. */
    static const uint16_t bare[] = {CAN_CMD_ESTOP, CAN_CMD_ENABLE, CAN_CMD_DISABLE, CAN_CMD_SAVE,
                                    CAN_CMD_CLEAR_FAULTS, CAN_CMD_KEEPALIVE, CAN_CMD_GET_STATUS,
                                    CAN_CMD_REC_STOP,     CAN_CMD_CAPTURE_STATUS};
    for (size_t i = 0; i < sizeof bare / sizeof bare[0]; ++i) {
        const can_cmd_t c = cmd_of(bare[i]);
        command(&c);
    }
    can_cmd_t c = cmd_of(CAN_CMD_SET_MODE);
    c.mode = 2u;
    command(&c);
    c.mode = 3u;
    command(&c);
    c = cmd_of(CAN_CMD_MOVE_TO);
    c.f0 = -12.25f;
    command(&c);
    c = cmd_of(CAN_CMD_SET_TRACKING);
    c.f0 = 20.5f;
    c.f1 = 0.3f;
    command(&c);
    c = cmd_of(CAN_CMD_SET_TRACKING_OFFSET);
    c.f0 = 7.1f;
    command(&c);
    c = cmd_of(CAN_CMD_SET_GAINS);
    c.rho = 0.8123f;
    c.eps_mm = 0.00512345f;
    c.delta_mm = 0.0100004f;
    command(&c);
    c.rho = 0.99996f;     /* rounds up to 10000 */
    c.eps_mm = 16.5f;     /* near the top of 24 bits */
    c.delta_mm = 3.3e-6f;
    command(&c);
    c = cmd_of(CAN_CMD_GET_PARAM);
    c.index = 0xA51Cu;
    command(&c);
    c = cmd_of(CAN_CMD_SET_PARAM);
    c.index = 0x0304u;
    c.value.type = PARAMS_FLOAT;
    c.value.f = -1.5e-3f;
    command(&c);
    c.index = 0x0102u;
    c.value.type = PARAMS_INT;
    c.value.i = -5;
    command(&c);
    c.value.i = 0x12345678;
    command(&c);
    c = cmd_of(CAN_CMD_RESTORE);
    c.source = 1u;
    command(&c);
    c.source = 0u;
    command(&c);
    c = cmd_of(CAN_CMD_UPLOAD);
    c.up.cs = CAN_UPLOAD_INITIATE;
    c.up.object = 1u;
    c.up.blksize = 127u;
    command(&c);
    c = cmd_of(CAN_CMD_UPLOAD);
    c.up.cs = CAN_UPLOAD_ACK;
    c.up.blksize = 0x5Au;
    c.up.ackseq = 0x3Cu;
    c.up.block = 0xA51Cu;
    command(&c);
    c = cmd_of(CAN_CMD_UPLOAD);
    c.up.cs = CAN_UPLOAD_ABORT;
    c.up.reason = 0xC3u;
    command(&c);

    /* Uneven patterns in every field, each trigger's sel nibble, the largest values. */
    c = cmd_of(CAN_CMD_REC_ARM);
    c.rec.trigger = 3u; /* RISE */
    c.rec.sel = 0xAu;
    c.rec.pre_pct = 0x63u;
    c.rec.decimation = 0xA51Cu;
    c.rec.level = -1234.5625f;
    command(&c);
    c.rec.trigger = 4u;
    c.rec.sel = 0x5u;
    c.rec.pre_pct = 0x2Au;
    c.rec.decimation = 0xFFFFu;
    c.rec.level = 3.0517578e-5f;
    command(&c);
    c = cmd_of(CAN_CMD_EXCITE_CFG);
    c.f0 = 5.25f;
    c.f1 = 0.0078125f;
    command(&c);
    c = cmd_of(CAN_CMD_EXCITE);
    c.ex.amp_v = 1.375f;
    c.ex.bit_ticks = 0xA51Cu;
    c.ex.bits = 0x1FF0u;
    command(&c);
    c.ex.amp_v = -9.5f;
    c.ex.bit_ticks = 0x5AC3u;
    c.ex.bits = 0xFFFFu;
    command(&c);

    spans_drive();
    spans_commands();
    return fflush(stdout) == 0 ? 0 : 1;
}
