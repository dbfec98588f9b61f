/* SPDX-License-Identifier: MIT */
/**
 * @file nvm_block.h
 * @brief The parameter block in NVM: 16-bit words
 *        [magic 0x5356][version][count][0][value lo, hi]*count[crc32 lo][crc32 hi],
 *        CRC-32 (IEEE 802.3, reflected) over the bytes of every word before it, low byte first.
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
#define NVM_BLOCK_VERSION 1u      /**< layout version; bump when params are appended */
#define NVM_BLOCK_WORDS_MAX 128   /**< room for 61 parameters */

/** Outcome of nvm_block_load besides the reason code. */
typedef enum {
    NVM_BLOCK_LOADED = 0, /**< a valid block was read into the parameters */
    NVM_BLOCK_BLANK = 1,  /**< erased storage: nothing saved yet (not an error) */
    NVM_BLOCK_BAD = 2     /**< a block exists but is corrupt or of another layout */
} nvm_block_status_t;

/** CRC-32 of n words taken as 2 bytes each, low first. Any context, bounded by n. */
uint32_t nvm_block_crc32(const uint16_t *words, int32_t n);

/** Write p as a block; SERVO_E_NVM when the device refuses. Background context. */
servo_err_t nvm_block_save(const servo_params_t *p);

/**
 * Read and check the block. LOADED: *out holds it (every value range-checked, whole set
 * checked). BLANK or BAD: *out untouched; *reason says why for BAD (SERVO_E_CRC,
 * SERVO_E_VERSION, SERVO_E_RANGE..., SERVO_E_NVM). Background context.
 */
nvm_block_status_t nvm_block_load(servo_params_t *out, servo_err_t *reason);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_NVM_BLOCK_H */
