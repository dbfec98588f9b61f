/* SPDX-License-Identifier: MIT */
/**
 * @file nvm_block.h
 * @brief The parameter block in NVM, kept in two banks so that a SAVE cut by a power loss
 *        never loses the previous one.
 *
 * Each bank holds a complete block of 16-bit words
 *   [magic 0x5356][version][count][sequence][value lo, hi]*count[crc32 lo][crc32 hi],
 * CRC-32 (IEEE 802.3, reflected) over the bytes of every word before it, low byte first.
 * Bank 0 starts at word 0, bank 1 at word NVM_BLOCK_BANK1_OFFSET; the device must hold
 * NVM_BLOCK_BANK1_OFFSET + the block's words (else SERVO_E_CAPACITY).
 *
 * The rule: a block is valid when its magic, version, count, CRC, every value's range and the
 * whole set check. The valid block with the newest sequence number is the parameter set
 * (serial-number arithmetic on 16 bits: a is newer than b when (a - b) mod 2^16 is in
 * 1..0x7FFF, so the number wraps; equal, or exactly half-way, counts bank 0 as newer). A save
 * writes the *other* bank, the one not holding the newest valid block (bank 0 when neither is
 * valid), with sequence newest + 1 (1 on the first save); it never touches the bank holding the
 * newest valid block, so a cut at any word leaves that block intact and loaded at the next boot.
 */
#ifndef SERVO_APP_NVM_BLOCK_H
#define SERVO_APP_NVM_BLOCK_H

#include <stdint.h>

#include "servo/app/params.h"
#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

#define NVM_BLOCK_MAGIC 0x5356u   /**< "SV" */
#define NVM_BLOCK_VERSION 5u      /**< layout version; bump when params are appended.
                                       2: word 3 is the bank's sequence number (was 0);
                                       3: q_filter appended (30 parameters);
                                       4: stall_travel_mm appended (31 parameters);
                                       5: model_na .. sliding_pole_hz appended (39 parameters,
                                          84 words). An older block is refused (SERVO_E_VERSION):
                                          the drive boots on defaults with PARAM_CRC once */
#define NVM_BLOCK_WORDS_MAX 128   /**< room for 61 parameters */
#define NVM_BLOCK_BANK1_OFFSET NVM_BLOCK_WORDS_MAX /**< word offset of bank 1 (bank 0: 0) */

/** Outcome of nvm_block_load besides the reason code. */
typedef enum {
    NVM_BLOCK_LOADED = 0, /**< a valid block was read into the parameters */
    NVM_BLOCK_BLANK = 1,  /**< erased storage: nothing saved yet (not an error) */
    NVM_BLOCK_BAD = 2     /**< a block exists but is corrupt or of another layout */
} nvm_block_status_t;

/** CRC-32 of n words taken as 2 bytes each, low first. Any context, bounded by n. */
uint32_t nvm_block_crc32(const uint16_t *words, int32_t n);

/**
 * Write p as a block into the bank not holding the newest valid block, with the next sequence
 * number. SERVO_E_CAPACITY when the device cannot hold both banks (nothing written);
 * SERVO_E_NVM when the device refuses or the write is cut (then the written bank is invalid and
 * the previous block still loads). Background context.
 */
servo_err_t nvm_block_save(const servo_params_t *p);

/**
 * Read and check both banks.
 * LOADED: at least one bank is valid; *out holds the newest valid block (every value
 *   range-checked, whole set checked). The other bank may be blank or corrupt (a cut save, or
 *   a bit flip in the older copy): that is not reported, because the drive runs on its last
 *   completed save, a cut SAVE never got its OK reply (the host repeats it), and the corrupt
 *   bank is the one the next save overwrites.
 * BLANK: every word of both banks erased (nothing saved yet); *out untouched.
 * BAD: no valid bank, and at least one is not erased; *out untouched; *reason is the reason of
 *   the non-blank bank whose sequence word looks newest (SERVO_E_CRC, SERVO_E_VERSION,
 *   SERVO_E_RANGE..., SERVO_E_NVM for a read error, SERVO_E_CAPACITY when the device cannot
 *   hold both banks). Background context.
 */
nvm_block_status_t nvm_block_load(servo_params_t *out, servo_err_t *reason);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_NVM_BLOCK_H */
