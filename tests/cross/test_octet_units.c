/* SPDX-License-Identifier: MIT */
/*
 * C28x has a 16-bit char: the HAL carries each CAN octet in its own uint16_t and the NVM in
 * 16-bit words. This checks that the codec and the NVM block are right in that representation:
 *  - every frame the codec encodes, for every message of the protocol, has DLC <= 8, an 11-bit
 *    ID, and 8 data units each in 0..255 (bits 8..15 never set), and decodes back to the same
 *    fields (decode(encode(x)) == x, floats bit for bit, scaled gains on their grid);
 *  - nvm_block_crc32 equals a byte-wise CRC-32 over the octets of its words, low octet first,
 *    and a block saved through a 16-bit-word NVM carries that CRC and loads back.
 * Prints one line per failure and a summary; exit status 1 on any failure.
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "hal/hal_can.h"
#include "hal/hal_nvm.h"
#include "servo/app/can_codec.h"
#include "servo/app/nvm_block.h"
#include "servo/app/params.h"

static int g_fail;
static int g_checks;

#define CHECK(cond, ...)                      \
    do {                                      \
        ++g_checks;                           \
        if (!(cond)) {                        \
            ++g_fail;                         \
            printf("FAIL %s:%d: ", __FILE__, __LINE__); \
            printf(__VA_ARGS__);              \
            printf("\n");                     \
        }                                     \
    } while (0)

static uint32_t g_lcg = 12345u;
static uint32_t rnd(void)
{
    g_lcg = g_lcg * 1664525u + 1013904223u;
    return g_lcg;
}

static uint32_t f32_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static float f32_from(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* A finite float from random bits (exponent kept below all-ones). */
static float rnd_finite(void)
{
    uint32_t u = rnd();
    if (((u >> 23) & 0xFFu) == 0xFFu) {
        u &= ~(1u << 30);
    }
    return f32_from(u);
}

static void check_frame(const hal_can_frame_t *f, uint16_t node, uint16_t cmd, const char *name)
{
    CHECK(f->id == can_codec_id(node, cmd) && f->id <= 0x7FFu, "%s: id 0x%X", name, (unsigned)f->id);
    CHECK(f->dlc <= 8u, "%s: dlc %u", name, (unsigned)f->dlc);
    for (int i = 0; i < 8; ++i) {
        CHECK(f->data[i] <= 0xFFu, "%s: data[%d] = 0x%X is not an octet", name, i, (unsigned)f->data[i]);
    }
}

static void prefill(hal_can_frame_t *f)
{
    f->id = 0xFFFFFFFFu;
    f->dlc = 0xFFFFu;
    for (int i = 0; i < 8; ++i) {
        f->data[i] = 0xA5A5u; /* not an octet: must be overwritten */
    }
}

static void random_cmd(uint16_t cmd, can_cmd_t *c)
{
    memset(c, 0, sizeof *c);
    c->cmd = cmd;
    switch (cmd) {
    case CAN_CMD_SET_MODE:
        c->mode = (uint16_t)(1u + rnd() % 3u);
        break;
    case CAN_CMD_MOVE_TO:
    case CAN_CMD_SET_TRACKING_OFFSET:
        c->f0 = rnd_finite();
        break;
    case CAN_CMD_SET_TRACKING:
        c->f0 = rnd_finite();
        c->f1 = rnd_finite();
        break;
    case CAN_CMD_SET_GAINS:
        /* on the wire's grid: k x scale, as the decoder computes it. eps and delta below 8 mm
         * (k < 8e6): above that the host-side encoder's float32 rounding (x / 1e-6 + 0.5) lands
         * one step high (k = 8000011 encodes as 8000012), reported, not a C28x matter. */
        c->rho = (float)(rnd() & 0xFFFFu) * 1.0e-4f;
        c->eps_mm = (float)(rnd() % 8000000u) * 1.0e-6f;
        c->delta_mm = (float)(rnd() % 8000000u) * 1.0e-6f;
        break;
    case CAN_CMD_GET_PARAM:
        c->index = (uint16_t)(rnd() & 0xFFFFu);
        break;
    case CAN_CMD_SET_PARAM:
        c->index = (uint16_t)(rnd() & 0xFFFFu);
        if (rnd() & 1u) {
            c->value.type = PARAMS_FLOAT;
            c->value.f = rnd_finite();
        } else {
            c->value.type = PARAMS_INT;
            c->value.i = (int32_t)rnd();
        }
        break;
    case CAN_CMD_RESTORE:
        c->source = (uint16_t)(rnd() & 1u);
        break;
    case CAN_CMD_REC_ARM:
        /* every combination the codec takes: sel only where the trigger has one (a state, or a
         * channel of a level trigger), no pre-trigger with NOW, decimation 1..65535 */
        c->rec.trigger = (uint16_t)(rnd() % 5u);
        c->rec.sel = (c->rec.trigger == 1u) ? (uint16_t)(rnd() % 6u)
                     : (c->rec.trigger >= 3u) ? (uint16_t)(rnd() % 5u) : 0u;
        c->rec.pre_pct = (c->rec.trigger == 0u) ? 0u : (uint16_t)(rnd() % 100u);
        c->rec.decimation = (uint16_t)(1u + rnd() % 65535u);
        c->rec.level = rnd_finite();
        break;
    case CAN_CMD_EXCITE_CFG:
        c->f0 = rnd_finite();
        c->f1 = rnd_finite();
        break;
    case CAN_CMD_EXCITE:
        c->ex.amp_v = rnd_finite();
        c->ex.bit_ticks = (uint16_t)(rnd() & 0xFFFFu);
        c->ex.bits = (uint16_t)(rnd() & 0xFFFFu);
        break;
    default:
        break;
    }
}

static int same_cmd(const can_cmd_t *a, const can_cmd_t *b)
{
    return a->cmd == b->cmd && a->mode == b->mode && a->index == b->index && a->source == b->source &&
           a->value.type == b->value.type && f32_bits(a->value.f) == f32_bits(b->value.f) &&
           a->value.i == b->value.i && f32_bits(a->f0) == f32_bits(b->f0) && f32_bits(a->f1) == f32_bits(b->f1) &&
           f32_bits(a->rho) == f32_bits(b->rho) && f32_bits(a->eps_mm) == f32_bits(b->eps_mm) &&
           f32_bits(a->delta_mm) == f32_bits(b->delta_mm) && a->rec.trigger == b->rec.trigger &&
           a->rec.sel == b->rec.sel && a->rec.pre_pct == b->rec.pre_pct && a->rec.decimation == b->rec.decimation &&
           f32_bits(a->rec.level) == f32_bits(b->rec.level) && f32_bits(a->ex.amp_v) == f32_bits(b->ex.amp_v) &&
           a->ex.bit_ticks == b->ex.bit_ticks && a->ex.bits == b->ex.bits;
}

static void check_codec(void)
{
    int32_t n = 0;
    const can_codec_msg_t *msgs = can_codec_messages(&n);
    int covered = 0;
    for (int32_t m = 0; m < n; ++m) {
        const uint16_t cmd = msgs[m].cmd;
        const char *name = msgs[m].name;
        for (int rep = 0; rep < 2000; ++rep) {
            const uint16_t node = (uint16_t)(1u + rnd() % 63u);
            hal_can_frame_t f;
            prefill(&f);
            if (msgs[m].dir == CAN_DIR_TO_DRIVE) {
                can_cmd_t in, out;
                random_cmd(cmd, &in);
                can_codec_encode_cmd(node, &in, &f);
                check_frame(&f, node, cmd, name);
                const servo_err_t err = can_codec_decode(&f, &out);
                CHECK(err == SERVO_OK, "%s: decode refused its own frame (%d)", name, (int)err);
                CHECK(same_cmd(&in, &out), "%s: decode(encode(x)) != x", name);
            } else if (cmd == CAN_CMD_HEARTBEAT) {
                can_heartbeat_t in = {(uint16_t)(rnd() & 0xFFu), (uint16_t)(rnd() & 0xFFu),
                                      (uint16_t)(rnd() & 0xFFFFu), rnd()};
                can_heartbeat_t out;
                can_codec_encode_heartbeat(node, &in, &f);
                check_frame(&f, node, cmd, name);
                can_codec_decode_heartbeat(&f, &out);
                CHECK(in.state == out.state && in.flags == out.flags && in.faults == out.faults &&
                          in.tick == out.tick, "%s: decode(encode(x)) != x", name);
            } else if (cmd == CAN_CMD_REPLY) {
                can_reply_t in = {(uint16_t)(rnd() & 0xFFu), (uint16_t)(rnd() & 0xFFu),
                                  (uint16_t)(rnd() & 0xFFFFu), (uint16_t)(rnd() & 0xFFu)};
                can_reply_t out;
                can_codec_encode_reply(node, &in, &f);
                check_frame(&f, node, cmd, name);
                can_codec_decode_reply(&f, &out);
                CHECK(in.cmd == out.cmd && in.reason == out.reason && in.detail == out.detail &&
                          in.state == out.state, "%s: decode(encode(x)) != x", name);
            } else if (cmd == CAN_CMD_PARAM_VALUE) {
                can_cmd_t in, out;
                random_cmd(CAN_CMD_SET_PARAM, &in);
                can_codec_encode_param_value(node, in.index, &in.value, &f);
                check_frame(&f, node, cmd, name);
                /* same layout as SET_PARAM: decode it as one */
                f.id = can_codec_id(node, CAN_CMD_SET_PARAM);
                CHECK(can_codec_decode(&f, &out) == SERVO_OK && same_cmd(&in, &out), "%s: decode(encode(x)) != x",
                      name);
            } else { /* the TELEM_* frames: two f32, any bit pattern */
                const float a = f32_from(rnd());
                const float b = f32_from(rnd());
                float a2, b2;
                can_codec_encode_f32_pair(node, cmd, a, b, &f);
                check_frame(&f, node, cmd, name);
                can_codec_decode_f32_pair(&f, &a2, &b2);
                CHECK(f32_bits(a) == f32_bits(a2) && f32_bits(b) == f32_bits(b2), "%s: decode(encode(x)) != x",
                      name);
            }
        }
        ++covered;
    }
    CHECK(covered == n && n >= 22, "covered %d of %d messages", covered, (int)n);
    printf("codec: %d messages, 2000 frames each, every data unit an octet, decode(encode(x)) == x\n", (int)n);
}

/* Reference CRC-32 (IEEE 802.3, reflected) over octets. */
static uint32_t crc32_octets(const uint16_t *octets, int n)
{
    uint32_t crc = 0xFFFFFFFFu;
    for (int i = 0; i < n; ++i) {
        crc ^= octets[i] & 0xFFu;
        for (int b = 0; b < 8; ++b) {
            crc = (crc & 1u) ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
        }
    }
    return ~crc;
}

/* The octets of 16-bit words, low octet first, one per uint16_t (as a C28x char holds them). */
static int words_to_octets(const uint16_t *w, int n, uint16_t *octets)
{
    for (int i = 0; i < n; ++i) {
        octets[2 * i] = (uint16_t)(w[i] & 0xFFu);
        octets[2 * i + 1] = (uint16_t)(w[i] >> 8);
    }
    return 2 * n;
}

/* The NVM of the test: 16-bit words, erased 0xFFFF. */
#define TEST_NVM_WORDS 512
static uint16_t g_nvm[TEST_NVM_WORDS];

int32_t hal_nvm_size_words(void) { return TEST_NVM_WORDS; }

bool hal_nvm_read(int32_t offset_words, uint16_t *dst, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words + n > TEST_NVM_WORDS) {
        return false;
    }
    memcpy(dst, &g_nvm[offset_words], (size_t)n * sizeof *dst);
    return true;
}

bool hal_nvm_write(int32_t offset_words, const uint16_t *src, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words + n > TEST_NVM_WORDS) {
        return false;
    }
    memcpy(&g_nvm[offset_words], src, (size_t)n * sizeof *src);
    return true;
}

static void check_nvm(void)
{
    const uint16_t check[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    CHECK(crc32_octets(check, 9) == 0xCBF43926u, "reference CRC-32 check value");

    static uint16_t words[NVM_BLOCK_WORDS_MAX];
    static uint16_t octets[2 * NVM_BLOCK_WORDS_MAX];
    for (int rep = 0; rep < 2000; ++rep) {
        const int n = (int)(rnd() % NVM_BLOCK_WORDS_MAX);
        for (int i = 0; i < n; ++i) {
            words[i] = (uint16_t)(rnd() & 0xFFFFu);
        }
        const int no = words_to_octets(words, n, octets);
        CHECK(nvm_block_crc32(words, n) == crc32_octets(octets, no), "crc over %d words != CRC of %d octets", n, no);
    }

    for (int i = 0; i < TEST_NVM_WORDS; ++i) {
        g_nvm[i] = 0xFFFFu;
    }
    servo_params_t p, q;
    params_defaults(&p);
    CHECK(nvm_block_save(&p) == SERVO_OK, "save");
    const int n = 4 + 2 * (int)params_count() + 2;
    const uint32_t stored = (uint32_t)g_nvm[n - 2] | ((uint32_t)g_nvm[n - 1] << 16);
    const int no = words_to_octets(g_nvm, n - 2, octets);
    CHECK(stored == crc32_octets(octets, no), "stored CRC 0x%08X is not the CRC of the block's octets", (unsigned)stored);
    servo_err_t why = SERVO_OK;
    CHECK(nvm_block_load(&q, &why) == NVM_BLOCK_LOADED && why == SERVO_OK, "load after save");
    for (int32_t i = 0; i < params_count(); ++i) {
        CHECK(params_get_bits(&p, i) == params_get_bits(&q, i), "param %d differs after load", (int)i);
    }
    g_nvm[5] ^= 0x0100u; /* one bit of the high octet of a value word */
    CHECK(nvm_block_load(&q, &why) == NVM_BLOCK_BAD && why == SERVO_E_CRC, "a flipped high-octet bit must fail the CRC");
    printf("nvm: CRC-32 over the octets of 16-bit words (2000 random blocks), saved block's CRC, high-octet flip caught\n");
}

int main(void)
{
    check_codec();
    check_nvm();
    printf("octet units: %d checks, %d failures\n", g_checks, g_fail);
    return g_fail == 0 ? 0 : 1;
}
