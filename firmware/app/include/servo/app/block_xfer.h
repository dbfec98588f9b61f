/* SPDX-License-Identifier: MIT */
/**
 * @file block_xfer.h
 * @brief The drive's side (server) of a block upload over CAN (issue 18, part 2): a large object
 *        (0: the recorder's capture; 1: reserved for a parameter set) streamed in blocks of up to
 *        127 segments of 7 bytes, each block acknowledged by the host with the last sequence number
 *        it received in order (the drive resends from there: resume after a lost frame), an end
 *        frame with the CRC-32, abort with a reason either way, and a timeout in the caller's
 *        ticks. The shape of CiA 301's SDO block upload on the drive's ID scheme; the frames are
 *        UPLOAD (host -> drive), UPLOAD_INFO and UPLOAD_SEG (drive -> host), can_codec.h, and the
 *        protocol page docs/can-protocol.md ("Block upload").
 *
 * Pure: no HAL, no static state; the frames go out through the caller's send function and the
 * data come in through the object's read function (see block_xfer_recorder_source). Background
 * context throughout: one owner, the background loop, which also owns the recorder's read-out.
 * No buffer of the object: each segment is read from the source when it is sent (at most three
 * 32-bit words), so a resend reads it again.
 *
 * Phases: IDLE -> (INITIATE accepted: UPLOAD_INFO) WAIT_START -> (START) SENDING the block ->
 * (all its segments sent) WAIT_ACK -> (ACK: resume at the acknowledged segment) SENDING ... ->
 * (ACK of the last segment: UPLOAD_INFO with end = 1) WAIT_END -> (END) IDLE. ABORT from the host
 * ends any phase in IDLE; so does the drive's own abort (timeout, the source unreadable), which
 * block_xfer_poll returns for the caller to send as a REPLY.
 */
#ifndef SERVO_APP_BLOCK_XFER_H
#define SERVO_APP_BLOCK_XFER_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
#include "servo/app/can_codec.h"
#include "servo/app/recorder.h"
#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

#define BLOCK_XFER_OBJECT_CAPTURE 0u /**< the recorder's capture (recorder_read_words) */
#define BLOCK_XFER_OBJECT_PARAMS 1u  /**< reserved: a parameter set */
#define BLOCK_XFER_OBJECTS (BLOCK_XFER_OBJECT_PARAMS + 1u)
#define BLOCK_XFER_BLKSIZE_MAX CAN_UPLOAD_SEQ_MAX /**< 127 segments per block */

/** Transfer phase (the detail of every REPLY the upload gets). */
typedef enum {
    BLOCK_XFER_IDLE = 0,
    BLOCK_XFER_WAIT_START = 1, /**< UPLOAD_INFO sent, waiting for START */
    BLOCK_XFER_SENDING = 2,    /**< segments of the current block going out */
    BLOCK_XFER_WAIT_ACK = 3,   /**< the block sent, waiting for its ACK */
    BLOCK_XFER_WAIT_END = 4    /**< the end (UPLOAD_INFO end = 1) sent, waiting for END */
} block_xfer_phase_t;

typedef struct block_xfer_source block_xfer_source_t;

/** The object's size in 32-bit words and its CRC-32 (zlib's, of its words as 4 little-endian
 *  bytes each), as of now; anything but SERVO_OK refuses the upload with that reason (the
 *  recorder: SERVO_E_STATE while not DONE or STOPPED, SERVO_E_BUSY with a request pending).
 *  Background context. */
typedef servo_err_t (*block_xfer_open_fn)(const block_xfer_source_t *src, int32_t *words, uint32_t *crc);

/** n_words (1..3) 32-bit words of the object from word offset_words into dst; anything but
 *  SERVO_OK aborts the upload with that reason. Background context. */
typedef servo_err_t (*block_xfer_read_fn)(const block_xfer_source_t *src, int32_t offset_words, uint32_t *dst,
                                          int32_t n_words);

/** One object's source: its two functions and what they read, the recorder (typed, so its
 *  adapter needs no conversion from void *) or anything else (ctx). */
struct block_xfer_source {
    block_xfer_open_fn open; /**< NULL: no such object (refused SERVO_E_UNKNOWN) */
    block_xfer_read_fn read;
    recorder_t *rec;         /**< block_xfer_recorder_source */
    void *ctx;               /**< other sources (a parameter set) */
};

/** The controller's transmit: true when it took the frame (false: the segment is offered again
 *  at the next poll, nothing is lost). Background context. */
typedef bool (*block_xfer_send_fn)(void *ctx, const hal_can_frame_t *frame);

/** What the caller answers a host frame with. */
typedef enum {
    BLOCK_XFER_ANS_NONE = 0,  /**< nothing now (START, ACK: the segments follow from block_xfer_poll) */
    BLOCK_XFER_ANS_REPLY = 1, /**< REPLY {cmd UPLOAD, reason, detail = phase after the frame} */
    BLOCK_XFER_ANS_FRAME = 2  /**< the frame in answer.frame (UPLOAD_INFO), an answer: never dropped */
} block_xfer_ans_kind_t;

typedef struct {
    block_xfer_ans_kind_t kind;
    servo_err_t reason;   /**< REPLY: 0 accepted (END, ABORT), else the refusal */
    uint16_t detail;      /**< REPLY: block_xfer_phase_t after the frame */
    hal_can_frame_t frame;
} block_xfer_answer_t;

/** The server. Nothing outside block_xfer.c touches the fields. */
typedef struct {
    block_xfer_source_t src[BLOCK_XFER_OBJECTS];
    uint32_t timeout_ticks; /**< host silence that aborts a transfer (0: never) */
    uint32_t last_ticks;    /**< the last progress: a host frame taken or a segment sent */
    block_xfer_phase_t phase;
    uint16_t object;
    uint16_t blksize;       /**< of the next block (the host may change it with each ACK) */
    uint16_t block;         /**< the current block's number (0 after START, mod 2^16) */
    uint16_t prev_block;    /**< the ACK that started the current block (or the end): block */
    uint16_t prev_ack;      /**< ... and ackseq: its repetition repeats the answer */
    uint16_t has_prev;
    int32_t words;          /**< the object's size in 32-bit words */
    uint32_t crc;
    int32_t segs;           /**< segments of the object: ceil(4 words / 7) */
    int32_t start;          /**< the current block's first segment (0-based over the object) */
    int32_t count;          /**< segments in the current block */
    int32_t sent;           /**< of them sent */
} block_xfer_t;

/** Clear to IDLE with no source and timeout_ticks. SERVO_E_NULL. Background context (boot). */
servo_err_t block_xfer_init(block_xfer_t *x, uint32_t timeout_ticks);

/** Bind object's source (src NULL or src->open NULL: none). SERVO_E_NULL, SERVO_E_UNKNOWN
 *  (object >= BLOCK_XFER_OBJECTS), SERVO_E_BUSY (a transfer running): nothing changed.
 *  Background context. */
servo_err_t block_xfer_set_source(block_xfer_t *x, uint16_t object, const block_xfer_source_t *src);

/** The timeout for the next transfers (and the running one). Background context. */
void block_xfer_set_timeout(block_xfer_t *x, uint32_t timeout_ticks);

/**
 * One UPLOAD frame from the host (decoded by can_codec_decode), at now_ticks; fills *ans with
 * the answer the caller sends (REPLY through its own reply path, a frame as an answer). Refusals
 * change nothing (not the timeout either) and answer a REPLY with the reason:
 *  - INITIATE: SERVO_E_BUSY (a transfer running), SERVO_E_UNKNOWN (no such object),
 *    SERVO_E_RANGE (blksize outside 1..127), the source's refusal (the recorder not DONE or
 *    STOPPED: SERVO_E_STATE; a request pending: SERVO_E_BUSY), SERVO_E_CAPACITY (more words than
 *    24 bits carry). Accepted: UPLOAD_INFO {blksize, end 0, words, crc}, WAIT_START.
 *  - START: SERVO_E_STATE unless WAIT_START (or block 0 not yet acknowledged: sent again from its
 *    first segment, so a START repeated after silence is harmless).
 *  - ACK: SERVO_E_STATE (no block sent), SERVO_E_RANGE (blksize), SERVO_E_SEQUENCE (neither the
 *    current block with ackseq <= the segments sent of it, nor a repetition of the ACK that started
 *    the current block). The current block's ACK resumes at segment start + ackseq in a new block,
 *    or, all acknowledged, answers UPLOAD_INFO end 1 (WAIT_END); a repeated ACK sends the current
 *    block again from its start (or the end again).
 *  - END: SERVO_E_STATE unless WAIT_END; accepted: IDLE, REPLY 0.
 *  - ABORT: IDLE from any phase, REPLY 0.
 * Background context.
 */
block_xfer_ans_kind_t block_xfer_command(block_xfer_t *x, uint16_t node, const can_upload_t *req,
                                         uint32_t now_ticks, block_xfer_answer_t *ans);

/**
 * Send up to max_frames segments of the current block through send (stops at the first refused).
 * SERVO_OK; or the drive's own abort, the transfer now IDLE, for the caller to answer with a
 * REPLY {cmd UPLOAD, reason, detail BLOCK_XFER_IDLE}: SERVO_E_TIMEOUT (no progress for
 * timeout_ticks: no host frame taken, no segment sent), or the read function's refusal.
 * Background context, every background poll.
 */
servo_err_t block_xfer_poll(block_xfer_t *x, uint16_t node, uint32_t now_ticks, int32_t max_frames,
                            block_xfer_send_fn send, void *send_ctx);

/** The phase. Any context. */
block_xfer_phase_t block_xfer_phase(const block_xfer_t *x);

/** Segments of an object of words 32-bit words: ceil(4 words / 7). Any context. */
static inline int32_t block_xfer_segments(int32_t words)
{
    return (words <= 0) ? 0 : (((words * 4) + (CAN_UPLOAD_SEG_BYTES - 1)) / CAN_UPLOAD_SEG_BYTES);
}

/** The recorder's capture as a source (open: recorder_header; read: recorder_read_words). The
 *  recorder must outlive the source. Background context. */
void block_xfer_recorder_source(recorder_t *r, block_xfer_source_t *out);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_BLOCK_XFER_H */
