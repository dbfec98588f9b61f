/* SPDX-License-Identifier: MIT */
#include "servo/app/can_codec.h"

#include <stdbool.h>
#include <stddef.h>

#include "servo/app/recorder.h"
#include "servo/app/wire.h"
#include "servo/fmath.h"

#define CAN_CODEC_RHO_SCALE 1.0e-4f
#define CAN_CODEC_GAIN_SCALE 1.0e-6f

static const can_codec_msg_t k_msgs[] = {
    {CAN_CMD_HEARTBEAT, "HEARTBEAT", CAN_DIR_TO_HOST},
    {CAN_CMD_ESTOP, "ESTOP", CAN_DIR_TO_DRIVE},
    {CAN_CMD_ENABLE, "ENABLE", CAN_DIR_TO_DRIVE},
    {CAN_CMD_DISABLE, "DISABLE", CAN_DIR_TO_DRIVE},
    {CAN_CMD_SET_MODE, "SET_MODE", CAN_DIR_TO_DRIVE},
    {CAN_CMD_MOVE_TO, "MOVE_TO", CAN_DIR_TO_DRIVE},
    {CAN_CMD_SET_TRACKING, "SET_TRACKING", CAN_DIR_TO_DRIVE},
    {CAN_CMD_SET_TRACKING_OFFSET, "SET_TRACKING_OFFSET", CAN_DIR_TO_DRIVE},
    {CAN_CMD_SET_GAINS, "SET_GAINS", CAN_DIR_TO_DRIVE},
    {CAN_CMD_GET_PARAM, "GET_PARAM", CAN_DIR_TO_DRIVE},
    {CAN_CMD_SET_PARAM, "SET_PARAM", CAN_DIR_TO_DRIVE},
    {CAN_CMD_PARAM_VALUE, "PARAM_VALUE", CAN_DIR_TO_HOST},
    {CAN_CMD_SAVE, "SAVE", CAN_DIR_TO_DRIVE},
    {CAN_CMD_RESTORE, "RESTORE", CAN_DIR_TO_DRIVE},
    {CAN_CMD_CLEAR_FAULTS, "CLEAR_FAULTS", CAN_DIR_TO_DRIVE},
    {CAN_CMD_KEEPALIVE, "KEEPALIVE", CAN_DIR_TO_DRIVE},
    {CAN_CMD_GET_STATUS, "GET_STATUS", CAN_DIR_TO_DRIVE},
    {CAN_CMD_REPLY, "REPLY", CAN_DIR_TO_HOST},
    {CAN_CMD_TELEM_POS, "TELEM_POS", CAN_DIR_TO_HOST},
    {CAN_CMD_TELEM_CTRL, "TELEM_CTRL", CAN_DIR_TO_HOST},
    {CAN_CMD_TELEM_BAND, "TELEM_BAND", CAN_DIR_TO_HOST},
    {CAN_CMD_TELEM_METER, "TELEM_METER", CAN_DIR_TO_HOST},
    {CAN_CMD_UPLOAD, "UPLOAD", CAN_DIR_TO_DRIVE},
    {CAN_CMD_UPLOAD_INFO, "UPLOAD_INFO", CAN_DIR_TO_HOST},
    {CAN_CMD_UPLOAD_SEG, "UPLOAD_SEG", CAN_DIR_TO_HOST},
    {CAN_CMD_REC_ARM, "REC_ARM", CAN_DIR_TO_DRIVE},
    {CAN_CMD_REC_STOP, "REC_STOP", CAN_DIR_TO_DRIVE},
    {CAN_CMD_CAPTURE_STATUS, "CAPTURE_STATUS", CAN_DIR_TO_DRIVE},
    {CAN_CMD_EXCITE_CFG, "EXCITE_CFG", CAN_DIR_TO_DRIVE},
    {CAN_CMD_EXCITE, "EXCITE", CAN_DIR_TO_DRIVE},
};

#define CAN_CODEC_N_MSGS ((int32_t)(sizeof k_msgs / sizeof k_msgs[0]))

const can_codec_msg_t *can_codec_messages(int32_t *count)
{
    *count = CAN_CODEC_N_MSGS;
    return k_msgs;
}

const can_codec_msg_t *can_codec_find(uint32_t cmd)
{
    for (int32_t i = 0; i < CAN_CODEC_N_MSGS; ++i) {
        if ((uint32_t)k_msgs[i].cmd == cmd) {
            return &k_msgs[i];
        }
    }
    return NULL;
}

uint32_t can_codec_id(uint16_t node, uint16_t cmd)
{
    return (((uint32_t)node << CAN_CODEC_CMD_BITS) | ((uint32_t)cmd & CAN_CODEC_CMD_MASK)) & 0x7FFu;
}

static void can_codec_clear_cmd(can_cmd_t *c, uint16_t cmd)
{
    c->cmd = cmd;
    c->mode = 0u;
    c->index = 0u;
    c->source = 0u;
    c->value.type = PARAMS_FLOAT;
    c->value.f = 0.0f;
    c->value.i = 0;
    c->f0 = 0.0f;
    c->f1 = 0.0f;
    c->rho = 0.0f;
    c->eps_mm = 0.0f;
    c->delta_mm = 0.0f;
    c->up.cs = 0u;
    c->up.object = 0u;
    c->up.blksize = 0u;
    c->up.ackseq = 0u;
    c->up.block = 0u;
    c->up.reason = 0u;
    c->rec.trigger = 0u;
    c->rec.sel = 0u;
    c->rec.pre_pct = 0u;
    c->rec.decimation = 0u;
    c->rec.level = 0.0f;
    c->ex.amp_v = 0.0f;
    c->ex.bit_ticks = 0u;
    c->ex.bits = 0u;
}

/* REC_ARM's format (the recorder checks the channel, the state and the pre share it gives). */
static servo_err_t can_codec_get_rec_arm(const uint16_t *b, can_rec_arm_t *r)
{
    const uint32_t b0 = wire_get_uint(b, 0, 1);
    r->trigger = (uint16_t)(b0 & 0x0Fu);
    r->sel = (uint16_t)(b0 >> 4);
    r->pre_pct = (uint16_t)wire_get_uint(b, 1, 1);
    r->decimation = (uint16_t)wire_get_uint(b, 2, 2);
    r->level = wire_get_f32(b, 4);
    if (!fmath_is_finite(r->level)) {
        return SERVO_E_NOT_FINITE; /* always: a NaN in an unused field is still a bad frame */
    }
    /* NOW and FAULT select nothing: their sel nibble must be 0. */
    const bool selects = r->trigger == (uint16_t)RECORDER_TRIG_STATE || r->trigger == (uint16_t)RECORDER_TRIG_RISE ||
                         r->trigger == (uint16_t)RECORDER_TRIG_FALL;
    if (r->trigger >= (uint16_t)RECORDER_TRIG_COUNT || (!selects && r->sel != 0u) || r->pre_pct > CAN_REC_PRE_PCT_MAX ||
        r->decimation == 0u) {
        return SERVO_E_RANGE;
    }
    return SERVO_OK;
}

static void can_codec_frame(uint16_t node, uint16_t cmd, hal_can_frame_t *f)
{
    f->id = can_codec_id(node, cmd);
    f->dlc = CAN_CODEC_DLC;
    for (int32_t i = 0; i < 8; ++i) {
        f->data[i] = 0u;
    }
}

/* Value of SET_PARAM / PARAM_VALUE at bytes 2..7. */
static servo_err_t can_codec_get_value(const uint16_t *b, params_value_t *v)
{
    const uint32_t type = wire_get_uint(b, 2, 1);
    const uint32_t raw = wire_get_uint(b, 4, 4);
    if (type == (uint32_t)PARAMS_FLOAT) {
        v->type = PARAMS_FLOAT;
        v->f = wire_bits_f32(raw);
        return fmath_is_finite(v->f) ? SERVO_OK : SERVO_E_NOT_FINITE;
    }
    if (type == (uint32_t)PARAMS_INT) {
        v->type = PARAMS_INT;
        v->i = (int32_t)raw; /* two's complement on every target */
        return SERVO_OK;
    }
    return SERVO_E_TYPE;
}

static void can_codec_put_value(uint16_t *b, uint16_t index, const params_value_t *v)
{
    wire_put_uint(b, 0, 2, index);
    wire_put_uint(b, 2, 1, (uint32_t)v->type);
    wire_put_uint(b, 4, 4, (v->type == PARAMS_FLOAT) ? wire_f32_bits(v->f) : (uint32_t)v->i);
}

servo_err_t can_codec_decode(const hal_can_frame_t *frame, can_cmd_t *out)
{
    const uint16_t cmd = (uint16_t)(frame->id & CAN_CODEC_CMD_MASK);
    can_codec_clear_cmd(out, cmd);
    const can_codec_msg_t *m = can_codec_find(cmd);
    if (m == NULL || m->dir != CAN_DIR_TO_DRIVE) {
        return SERVO_E_UNKNOWN;
    }
    /* ESTOP and DISABLE carry nothing and make the axis safer: any length 0..8 is taken, so
     * they never depend on padding; so are REC_STOP and CAPTURE_STATUS (no fields: DLC 0 on the
     * wire, the 8 zero bytes of the codec's encoding too). Every other command has exactly
     * CAN_CODEC_DLC bytes. */
    const bool any_length = (cmd == CAN_CMD_ESTOP || cmd == CAN_CMD_DISABLE || cmd == CAN_CMD_REC_STOP ||
                             cmd == CAN_CMD_CAPTURE_STATUS);
    if (frame->dlc > CAN_CODEC_DLC || (!any_length && frame->dlc != CAN_CODEC_DLC)) {
        return SERVO_E_LENGTH;
    }
    const uint16_t *b = frame->data;
    switch (cmd) {
    case CAN_CMD_SET_MODE:
        out->mode = (uint16_t)wire_get_uint(b, 0, 1);
        return (out->mode >= 1u && out->mode <= 3u) ? SERVO_OK : SERVO_E_RANGE;
    case CAN_CMD_MOVE_TO:
    case CAN_CMD_SET_TRACKING_OFFSET:
        out->f0 = wire_get_f32(b, 0);
        return fmath_is_finite(out->f0) ? SERVO_OK : SERVO_E_NOT_FINITE;
    case CAN_CMD_SET_TRACKING:
    case CAN_CMD_EXCITE_CFG:
        out->f0 = wire_get_f32(b, 0);
        out->f1 = wire_get_f32(b, 4);
        return (fmath_is_finite(out->f0) && fmath_is_finite(out->f1)) ? SERVO_OK : SERVO_E_NOT_FINITE;
    case CAN_CMD_REC_ARM:
        return can_codec_get_rec_arm(b, &out->rec);
    case CAN_CMD_EXCITE:
        out->ex.amp_v = wire_get_f32(b, 0);
        out->ex.bit_ticks = (uint16_t)wire_get_uint(b, 4, 2);
        out->ex.bits = (uint16_t)wire_get_uint(b, 6, 2);
        return fmath_is_finite(out->ex.amp_v) ? SERVO_OK : SERVO_E_NOT_FINITE;
    case CAN_CMD_SET_GAINS:
        out->rho = (float)wire_get_uint(b, 0, 2) * CAN_CODEC_RHO_SCALE;
        out->eps_mm = (float)wire_get_uint(b, 2, 3) * CAN_CODEC_GAIN_SCALE;
        out->delta_mm = (float)wire_get_uint(b, 5, 3) * CAN_CODEC_GAIN_SCALE;
        return SERVO_OK;
    case CAN_CMD_GET_PARAM:
        out->index = (uint16_t)wire_get_uint(b, 0, 2);
        return SERVO_OK;
    case CAN_CMD_SET_PARAM:
        out->index = (uint16_t)wire_get_uint(b, 0, 2);
        return can_codec_get_value(b, &out->value);
    case CAN_CMD_RESTORE:
        out->source = (uint16_t)wire_get_uint(b, 0, 1);
        return (out->source <= 1u) ? SERVO_OK : SERVO_E_RANGE;
    case CAN_CMD_UPLOAD:
        out->up.cs = (uint16_t)wire_get_uint(b, 0, 1);
        out->up.object = (uint16_t)wire_get_uint(b, 1, 1);
        out->up.blksize = (uint16_t)wire_get_uint(b, 2, 1);
        out->up.ackseq = (uint16_t)wire_get_uint(b, 3, 1);
        out->up.block = (uint16_t)wire_get_uint(b, 4, 2);
        out->up.reason = (uint16_t)wire_get_uint(b, 6, 1);
        return (out->up.cs < (uint16_t)CAN_UPLOAD_CS_COUNT) ? SERVO_OK : SERVO_E_RANGE;
    default:
        return SERVO_OK; /* no fields */
    }
}

/* Nearest integer of a non-negative scaled value, limited to max (host-side encoding). */
static uint32_t can_codec_scaled(float x, float scale, uint32_t max)
{
    const float q = x / scale + 0.5f;
    if (!(q > 0.0f)) {
        return 0u;
    }
    return (q >= (float)max) ? max : (uint32_t)q;
}

void can_codec_encode_cmd(uint16_t node, const can_cmd_t *cmd, hal_can_frame_t *frame)
{
    can_codec_frame(node, cmd->cmd, frame);
    uint16_t *b = frame->data;
    switch (cmd->cmd) {
    case CAN_CMD_SET_MODE:
        wire_put_uint(b, 0, 1, cmd->mode);
        break;
    case CAN_CMD_MOVE_TO:
    case CAN_CMD_SET_TRACKING_OFFSET:
        wire_put_f32(b, 0, cmd->f0);
        break;
    case CAN_CMD_SET_TRACKING:
    case CAN_CMD_EXCITE_CFG:
        wire_put_f32(b, 0, cmd->f0);
        wire_put_f32(b, 4, cmd->f1);
        break;
    case CAN_CMD_REC_ARM:
        wire_put_uint(b, 0, 1, ((uint32_t)cmd->rec.trigger & 0x0Fu) | (((uint32_t)cmd->rec.sel & 0x0Fu) << 4));
        wire_put_uint(b, 1, 1, cmd->rec.pre_pct);
        wire_put_uint(b, 2, 2, cmd->rec.decimation);
        wire_put_f32(b, 4, cmd->rec.level);
        break;
    case CAN_CMD_EXCITE:
        wire_put_f32(b, 0, cmd->ex.amp_v);
        wire_put_uint(b, 4, 2, cmd->ex.bit_ticks);
        wire_put_uint(b, 6, 2, cmd->ex.bits);
        break;
    case CAN_CMD_SET_GAINS:
        wire_put_uint(b, 0, 2, can_codec_scaled(cmd->rho, CAN_CODEC_RHO_SCALE, 0xFFFFu));
        wire_put_uint(b, 2, 3, can_codec_scaled(cmd->eps_mm, CAN_CODEC_GAIN_SCALE, 0xFFFFFFu));
        wire_put_uint(b, 5, 3, can_codec_scaled(cmd->delta_mm, CAN_CODEC_GAIN_SCALE, 0xFFFFFFu));
        break;
    case CAN_CMD_GET_PARAM:
        wire_put_uint(b, 0, 2, cmd->index);
        break;
    case CAN_CMD_SET_PARAM:
        can_codec_put_value(b, cmd->index, &cmd->value);
        break;
    case CAN_CMD_RESTORE:
        wire_put_uint(b, 0, 1, cmd->source);
        break;
    case CAN_CMD_UPLOAD:
        wire_put_uint(b, 0, 1, cmd->up.cs);
        wire_put_uint(b, 1, 1, cmd->up.object);
        wire_put_uint(b, 2, 1, cmd->up.blksize);
        wire_put_uint(b, 3, 1, cmd->up.ackseq);
        wire_put_uint(b, 4, 2, cmd->up.block);
        wire_put_uint(b, 6, 1, cmd->up.reason);
        break;
    default:
        break;
    }
}

void can_codec_encode_heartbeat(uint16_t node, const can_heartbeat_t *hb, hal_can_frame_t *frame)
{
    can_codec_frame(node, CAN_CMD_HEARTBEAT, frame);
    wire_put_uint(frame->data, 0, 1, hb->state);
    wire_put_uint(frame->data, 1, 1, hb->flags);
    wire_put_uint(frame->data, 2, 2, hb->faults);
    wire_put_uint(frame->data, 4, 4, hb->tick);
}

void can_codec_decode_heartbeat(const hal_can_frame_t *frame, can_heartbeat_t *hb)
{
    hb->state = (uint16_t)wire_get_uint(frame->data, 0, 1);
    hb->flags = (uint16_t)wire_get_uint(frame->data, 1, 1);
    hb->faults = (uint16_t)wire_get_uint(frame->data, 2, 2);
    hb->tick = wire_get_uint(frame->data, 4, 4);
}

void can_codec_encode_reply(uint16_t node, const can_reply_t *r, hal_can_frame_t *frame)
{
    can_codec_frame(node, CAN_CMD_REPLY, frame);
    wire_put_uint(frame->data, 0, 1, r->cmd);
    wire_put_uint(frame->data, 1, 1, r->reason);
    wire_put_uint(frame->data, 2, 2, r->detail);
    wire_put_uint(frame->data, 4, 1, r->state);
}

void can_codec_decode_reply(const hal_can_frame_t *frame, can_reply_t *r)
{
    r->cmd = (uint16_t)wire_get_uint(frame->data, 0, 1);
    r->reason = (uint16_t)wire_get_uint(frame->data, 1, 1);
    r->detail = (uint16_t)wire_get_uint(frame->data, 2, 2);
    r->state = (uint16_t)wire_get_uint(frame->data, 4, 1);
}

void can_codec_encode_param_value(uint16_t node, uint16_t index, const params_value_t *v,
                                  hal_can_frame_t *frame)
{
    can_codec_frame(node, CAN_CMD_PARAM_VALUE, frame);
    can_codec_put_value(frame->data, index, v);
}

void can_codec_encode_f32_pair(uint16_t node, uint16_t cmd, float a, float b, hal_can_frame_t *frame)
{
    can_codec_frame(node, cmd, frame);
    wire_put_f32(frame->data, 0, a);
    wire_put_f32(frame->data, 4, b);
}

void can_codec_decode_f32_pair(const hal_can_frame_t *frame, float *a, float *b)
{
    *a = wire_get_f32(frame->data, 0);
    *b = wire_get_f32(frame->data, 4);
}

void can_codec_encode_upload_info(uint16_t node, const can_upload_info_t *info, hal_can_frame_t *frame)
{
    can_codec_frame(node, CAN_CMD_UPLOAD_INFO, frame);
    wire_put_uint(frame->data, 0, 1, ((uint32_t)info->blksize & 0x7Fu) | (((uint32_t)info->end & 1u) << 7));
    wire_put_uint(frame->data, 1, 3, info->words);
    wire_put_uint(frame->data, 4, 4, info->crc);
}

void can_codec_decode_upload_info(const hal_can_frame_t *frame, can_upload_info_t *info)
{
    const uint32_t b0 = wire_get_uint(frame->data, 0, 1);
    info->blksize = (uint16_t)(b0 & 0x7Fu);
    info->end = (uint16_t)(b0 >> 7);
    info->words = wire_get_uint(frame->data, 1, 3);
    info->crc = wire_get_uint(frame->data, 4, 4);
}

void can_codec_encode_upload_seg(uint16_t node, const can_upload_seg_t *seg, hal_can_frame_t *frame)
{
    can_codec_frame(node, CAN_CMD_UPLOAD_SEG, frame);
    wire_put_uint(frame->data, 0, 1, ((uint32_t)seg->seq & 0x7Fu) | (((uint32_t)seg->last & 1u) << 7));
    for (int32_t i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        wire_put_uint(frame->data, 1 + i, 1, seg->data[i]);
    }
}

void can_codec_decode_upload_seg(const hal_can_frame_t *frame, can_upload_seg_t *seg)
{
    const uint32_t b0 = wire_get_uint(frame->data, 0, 1);
    seg->seq = (uint16_t)(b0 & 0x7Fu);
    seg->last = (uint16_t)(b0 >> 7);
    for (int32_t i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        seg->data[i] = (uint16_t)wire_get_uint(frame->data, 1 + i, 1);
    }
}
