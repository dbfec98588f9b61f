/* SPDX-License-Identifier: MIT */
/**
 * @file can_codec.h
 * @brief The drive's CAN protocol: classic 2.0A, ID = node_id << 5 | cmd (node 1..63, cmd
 *        0..31), 8-byte frames, little-endian fields packed with shifts (see servo.dbc and
 *        the README's frame table). Pure functions: no state, no HAL.
 *
 * Decoding checks the format only (length, known command, finite floats, enumerations);
 * physical ranges and the drive state are checked by servo_poll and the control interrupt.
 */
#ifndef SERVO_APP_CAN_CODEC_H
#define SERVO_APP_CAN_CODEC_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
#include "servo/app/params.h"
#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Command IDs (the low 5 bits of the CAN ID). Part of the protocol: never renumber. */
typedef enum {
    CAN_CMD_HEARTBEAT = 0x00,     /**< drive -> host, cyclic */
    CAN_CMD_ESTOP = 0x01,         /**< host -> drive: disable now, latch ESTOP */
    CAN_CMD_ENABLE = 0x02,
    CAN_CMD_DISABLE = 0x03,
    CAN_CMD_SET_MODE = 0x04,      /**< mode u8: 1 HOLD, 2 POSITIONING, 3 TRACKING */
    CAN_CMD_MOVE_TO = 0x05,       /**< target_mm f32 */
    CAN_CMD_SET_TRACKING = 0x06,  /**< amp_mm f32, freq_hz f32 */
    CAN_CMD_SET_TRACKING_OFFSET = 0x07, /**< offset_mm f32 */
    CAN_CMD_SET_GAINS = 0x08,     /**< rho u16 1e-4, eps u24 1e-6 mm, delta u24 1e-6 mm */
    CAN_CMD_GET_PARAM = 0x09,     /**< index u16 */
    CAN_CMD_SET_PARAM = 0x0A,     /**< index u16, type u8, value f32|i32 */
    CAN_CMD_PARAM_VALUE = 0x0B,   /**< drive -> host: answer to GET/SET_PARAM */
    CAN_CMD_SAVE = 0x0C,
    CAN_CMD_RESTORE = 0x0D,       /**< source u8: 0 NVM, 1 defaults */
    CAN_CMD_CLEAR_FAULTS = 0x0E,
    CAN_CMD_KEEPALIVE = 0x0F,     /**< host heartbeat: feeds the watchdog, no answer */
    CAN_CMD_GET_STATUS = 0x10,    /**< answered by a heartbeat; does not feed the watchdog */
    CAN_CMD_REPLY = 0x11,         /**< drive -> host: cmd u8, reason u8, detail u16, state u8 */
    CAN_CMD_TELEM_POS = 0x12,     /**< drive -> host: pos_mm f32, err_mm f32 */
    CAN_CMD_TELEM_CTRL = 0x13,    /**< drive -> host: s_mm f32, cmd_v f32 */
    CAN_CMD_TELEM_BAND = 0x14,    /**< drive -> host: band_mm f32, meter_band_mm f32 */
    CAN_CMD_TELEM_METER = 0x15,   /**< drive -> host: delta_mm f32, mid_mm f32 */
    CAN_CMD_UPLOAD = 0x16,        /**< host -> drive: block upload (cs u8, object, blksize, ackseq, block, reason) */
    CAN_CMD_UPLOAD_INFO = 0x17,   /**< drive -> host: blksize u7, end u1, words u24, crc u32 */
    CAN_CMD_UPLOAD_SEG = 0x18,    /**< drive -> host: seq u7, last u1, 7 data bytes */
    CAN_CMD_REC_ARM = 0x19,       /**< trigger u4, sel u4, pre_pct u8, decimation u16, level f32 */
    CAN_CMD_REC_STOP = 0x1A,      /**< no fields (any length 0..8) */
    CAN_CMD_CAPTURE_STATUS = 0x1B,/**< no fields (any length 0..8): REPLY detail = recorder | excite << 8 */
    CAN_CMD_EXCITE_CFG = 0x1C,    /**< window_mm f32, fe_max_mm f32 */
    CAN_CMD_EXCITE = 0x1D         /**< amp_v f32, bit_ticks u16, bits u16 */
} can_cmd_id_t;

/** REC_ARM's largest pre-trigger share, percent of the capture's length. */
#define CAN_REC_PRE_PCT_MAX 99u

/** UPLOAD's client command specifier (byte 0; the names of CiA 301's SDO block upload). */
typedef enum {
    CAN_UPLOAD_INITIATE = 0, /**< object, blksize: the drive answers UPLOAD_INFO or refuses (REPLY) */
    CAN_UPLOAD_START = 1,    /**< send block 0 */
    CAN_UPLOAD_ACK = 2,      /**< block, ackseq (last seq received in order), blksize of the next block */
    CAN_UPLOAD_END = 3,      /**< the host took the end (CRC checked): the drive goes idle (REPLY 0) */
    CAN_UPLOAD_ABORT = 4,    /**< reason: the drive goes idle (REPLY 0) */
    CAN_UPLOAD_CS_COUNT = 5
} can_upload_cs_t;

#define CAN_UPLOAD_SEG_BYTES 7   /**< payload bytes of one UPLOAD_SEG */
#define CAN_UPLOAD_SEQ_MAX 127u  /**< sequence numbers 1..127: the largest block */
#define CAN_UPLOAD_WORDS_MAX 0xFFFFFFu /**< UPLOAD_INFO's words field is 24 bits */

/** UPLOAD's fields (those cs does not use are zero on the wire and not checked). */
typedef struct {
    uint16_t cs;      /**< can_upload_cs_t */
    uint16_t object;  /**< INITIATE: 0 the recorder's capture, 1 a parameter set (reserved) */
    uint16_t blksize; /**< INITIATE, ACK: segments per block the host takes, 1..127 */
    uint16_t ackseq;  /**< ACK: last sequence number received in order, 0..blksize */
    uint16_t block;   /**< ACK: the block acknowledged (0 = the first after START, mod 2^16) */
    uint16_t reason;  /**< ABORT: servo_err_t */
} can_upload_t;

/** UPLOAD_INFO: the answer to INITIATE (end 0) and the end of the upload (end 1). */
typedef struct {
    uint16_t blksize; /**< the block size the drive uses, 1..127 (7 bits) */
    uint16_t end;     /**< 0: answer to INITIATE, 1: every segment acknowledged */
    uint32_t words;   /**< the object's size in 32-bit words (24 bits) */
    uint32_t crc;     /**< CRC-32 (zlib's) of the object's bytes, 4 little-endian bytes per word */
} can_upload_info_t;

/** UPLOAD_SEG: one segment. Segment i of the upload (0-based, over all blocks) carries the
 *  object's bytes 7i .. 7i + 6 (bytes past the end are 0). */
typedef struct {
    uint16_t seq;   /**< 1..127 within its block */
    uint16_t last;  /**< 1: the object's last segment */
    uint16_t data[CAN_UPLOAD_SEG_BYTES]; /**< one byte per uint16_t (low 8 bits) */
} can_upload_seg_t;

#define CAN_CODEC_CMD_BITS 5u
#define CAN_CODEC_CMD_MASK 0x1Fu
#define CAN_CODEC_NODE_MASK 0x7E0u  /**< acceptance mask: the node bits */
#define CAN_CODEC_DLC 8u

/** Direction of a message. */
typedef enum { CAN_DIR_TO_DRIVE = 0, CAN_DIR_TO_HOST = 1 } can_dir_t;

/** One message of the protocol (the DBC test walks this table). */
typedef struct {
    uint16_t cmd;
    const char *name;
    can_dir_t dir;
} can_codec_msg_t;

/** Every message; *count receives their number. Any context. */
const can_codec_msg_t *can_codec_messages(int32_t *count);

/** The table row of cmd, or NULL for an unused command ID. Any context. */
const can_codec_msg_t *can_codec_find(uint32_t cmd);

/** REC_ARM's fields (byte 0: trigger in bits 0-3, sel in bits 4-7). */
typedef struct {
    uint16_t trigger;    /**< recorder_trigger_t, 0..4 */
    uint16_t sel;        /**< level triggers: recorder_channel_t; STATE: servo_state_t; else 0 */
    uint16_t pre_pct;    /**< pre-trigger records in percent of the length, 0..99 */
    uint16_t decimation; /**< 1..65535 */
    float level;         /**< level triggers' threshold (finite whatever the trigger) */
} can_rec_arm_t;

/** EXCITE's fields. */
typedef struct {
    float amp_v;         /**< dither amplitude (finite; the range is the interrupt's check) */
    uint16_t bit_ticks;  /**< ticks per PRBS bit (>= 1: the interrupt's check) */
    uint16_t bits;       /**< run length in bits (1..EXCITE_BITS_MAX: the interrupt's check) */
} can_excite_t;

/** A decoded host -> drive command. Fields not used by cmd are zero. */
typedef struct {
    uint16_t cmd;
    uint16_t mode;          /**< SET_MODE */
    uint16_t index;         /**< GET_PARAM, SET_PARAM */
    uint16_t source;        /**< RESTORE */
    params_value_t value;   /**< SET_PARAM */
    float f0;               /**< MOVE_TO target_mm, SET_TRACKING amp_mm, SET_TRACKING_OFFSET offset_mm,
                                 EXCITE_CFG window_mm */
    float f1;               /**< SET_TRACKING freq_hz, EXCITE_CFG fe_max_mm */
    float rho, eps_mm, delta_mm; /**< SET_GAINS */
    can_upload_t up;        /**< UPLOAD */
    can_rec_arm_t rec;      /**< REC_ARM */
    can_excite_t ex;        /**< EXCITE */
} can_cmd_t;

/** CAN ID of cmd for node. Any context. */
uint32_t can_codec_id(uint16_t node, uint16_t cmd);

/**
 * Decode a host -> drive frame (its ID's node bits are not checked here). out->cmd is set
 * even when refused, for the reply. SERVO_E_LENGTH (dlc != 8; ESTOP, DISABLE, REC_STOP and
 * CAPTURE_STATUS: dlc > 8, any shorter length is taken), SERVO_E_UNKNOWN (unused ID or
 * a drive -> host message), SERVO_E_NOT_FINITE, SERVO_E_RANGE (mode, source, UPLOAD's cs; REC_ARM's
 * trigger > 4, sel != 0 for the NOW and FAULT triggers, pre_pct > 99, decimation 0), SERVO_E_TYPE.
 * Background context.
 */
servo_err_t can_codec_decode(const hal_can_frame_t *frame, can_cmd_t *out);

/** Encode a host -> drive command (for hosts and tests). Any context. */
void can_codec_encode_cmd(uint16_t node, const can_cmd_t *cmd, hal_can_frame_t *frame);

/** HEARTBEAT content. */
typedef struct {
    uint16_t state;   /**< servo_state_t */
    uint16_t flags;   /**< SERVO_FLAG_* (8 bits) */
    uint16_t faults;  /**< SERVO_FAULT_* (16 bits) */
    uint32_t tick;    /**< control ticks since boot (wraps) */
} can_heartbeat_t;

/** REPLY content. */
typedef struct {
    uint16_t cmd;     /**< the command answered */
    uint16_t reason;  /**< servo_err_t; 0 = accepted */
    uint16_t detail;  /**< parameter index for GET/SET_PARAM, else 0 */
    uint16_t state;   /**< servo_state_t after the command */
} can_reply_t;

void can_codec_encode_heartbeat(uint16_t node, const can_heartbeat_t *hb, hal_can_frame_t *frame);
void can_codec_decode_heartbeat(const hal_can_frame_t *frame, can_heartbeat_t *hb);
void can_codec_encode_reply(uint16_t node, const can_reply_t *r, hal_can_frame_t *frame);
void can_codec_decode_reply(const hal_can_frame_t *frame, can_reply_t *r);
/** PARAM_VALUE (same layout as SET_PARAM). */
void can_codec_encode_param_value(uint16_t node, uint16_t index, const params_value_t *v,
                                  hal_can_frame_t *frame);
/** Two f32 fields (the TELEM_* frames). */
void can_codec_encode_f32_pair(uint16_t node, uint16_t cmd, float a, float b, hal_can_frame_t *frame);
void can_codec_decode_f32_pair(const hal_can_frame_t *frame, float *a, float *b);
/** UPLOAD_INFO and UPLOAD_SEG (drive -> host; decode for hosts and tests). Fields are masked to
 *  their widths (blksize and seq 7 bits, words 24 bits). Any context. */
void can_codec_encode_upload_info(uint16_t node, const can_upload_info_t *info, hal_can_frame_t *frame);
void can_codec_decode_upload_info(const hal_can_frame_t *frame, can_upload_info_t *info);
void can_codec_encode_upload_seg(uint16_t node, const can_upload_seg_t *seg, hal_can_frame_t *frame);
void can_codec_decode_upload_seg(const hal_can_frame_t *frame, can_upload_seg_t *seg);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_CAN_CODEC_H */
