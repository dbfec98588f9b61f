/* SPDX-License-Identifier: MIT */
#include "servo/app/nvm_block.h"

#include <stdbool.h>
#include <stddef.h>

#include "hal/hal_nvm.h"

#define NVM_BLOCK_HEADER 4
#define NVM_BLOCK_SEQ_WORD 3
#define NVM_BLOCK_ERASED 0xFFFFu
#define NVM_BLOCK_BANKS 2
#define NVM_BLOCK_VERIFY_CHUNK 8

/* What one bank holds. */
typedef enum { NVM_BANK_BLANK = 0, NVM_BANK_VALID = 1, NVM_BANK_BAD = 2 } nvm_bank_t;

/* Static: the block is too large for a C28x stack frame and is only used from background. */
static uint16_t g_nvm_words[NVM_BLOCK_WORDS_MAX];
static servo_params_t g_nvm_cand;

uint32_t nvm_block_crc32(const uint16_t *words, int32_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    for (int32_t i = 0; i < n; ++i) {
        for (int32_t half = 0; half < 2; ++half) {
            crc ^= ((uint32_t)words[i] >> (8u * (uint32_t)half)) & 0xFFu;
            for (int32_t bit = 0; bit < 8; ++bit) {
                const uint32_t mask = (uint32_t)0u - (crc & 1u);
                crc = (crc >> 1) ^ (0xEDB88320u & mask);
            }
        }
    }
    return ~crc;
}

static int32_t nvm_block_words(int32_t count)
{
    return NVM_BLOCK_HEADER + 2 * count + 2;
}

static int32_t nvm_bank_offset(int32_t bank)
{
    return (bank == 0) ? 0 : NVM_BLOCK_BANK1_OFFSET;
}

/* Serial-number arithmetic on 16 bits: a is newer than b when (a - b) mod 2^16 is 1..0x7FFF. */
static bool nvm_seq_newer(uint16_t a, uint16_t b)
{
    const uint32_t d = ((uint32_t)a - (uint32_t)b) & 0xFFFFu;
    return d != 0u && d < 0x8000u;
}

/* Both banks fit the block format and the device. */
static bool nvm_block_fits(int32_t n)
{
    return n <= NVM_BLOCK_WORDS_MAX && NVM_BLOCK_BANK1_OFFSET + n <= hal_nvm_size_words();
}

/*
 * Read bank (n words) into g_nvm_words and check it. VALID: *cand holds the block. *seq is the
 * sequence word as read (0 when the read failed); *reason says why for BAD (SERVO_E_NVM: the
 * read failed).
 */
static nvm_bank_t nvm_bank_check(int32_t bank, int32_t n, servo_params_t *cand, uint16_t *seq,
                                 servo_err_t *reason)
{
    const int32_t count = params_count();
    *seq = 0u;
    *reason = SERVO_OK;
    if (!hal_nvm_read(nvm_bank_offset(bank), g_nvm_words, n)) {
        *reason = SERVO_E_NVM;
        return NVM_BANK_BAD;
    }
    bool blank = true;
    for (int32_t i = 0; i < n; ++i) {
        if (g_nvm_words[i] != NVM_BLOCK_ERASED) {
            blank = false;
        }
    }
    if (blank) {
        return NVM_BANK_BLANK;
    }
    *seq = g_nvm_words[NVM_BLOCK_SEQ_WORD];
    if (g_nvm_words[0] != NVM_BLOCK_MAGIC) {
        *reason = SERVO_E_CRC; /* not a block of ours: corrupt header */
        return NVM_BANK_BAD;
    }
    if (g_nvm_words[1] != NVM_BLOCK_VERSION || (int32_t)g_nvm_words[2] != count) {
        *reason = SERVO_E_VERSION;
        return NVM_BANK_BAD;
    }
    const uint32_t crc = (uint32_t)g_nvm_words[n - 2] | ((uint32_t)g_nvm_words[n - 1] << 16);
    if (crc != nvm_block_crc32(g_nvm_words, n - 2)) {
        *reason = SERVO_E_CRC;
        return NVM_BANK_BAD;
    }
    params_defaults(cand);
    for (int32_t i = 0; i < count; ++i) {
        const uint32_t bits = (uint32_t)g_nvm_words[NVM_BLOCK_HEADER + 2 * i] |
                              ((uint32_t)g_nvm_words[NVM_BLOCK_HEADER + 2 * i + 1] << 16);
        const servo_err_t err = params_set_bits(cand, i, bits);
        if (err != SERVO_OK) {
            *reason = err;
            return NVM_BANK_BAD;
        }
    }
    const servo_err_t err = params_check(cand);
    if (err != SERVO_OK) {
        *reason = err;
        return NVM_BANK_BAD;
    }
    return NVM_BANK_VALID;
}

/* Read back n words at offset and compare with g_nvm_words. */
static bool nvm_block_verify(int32_t offset, int32_t n)
{
    uint16_t chunk[NVM_BLOCK_VERIFY_CHUNK];
    for (int32_t at = 0; at < n; at += NVM_BLOCK_VERIFY_CHUNK) {
        const int32_t len = (n - at < NVM_BLOCK_VERIFY_CHUNK) ? n - at : NVM_BLOCK_VERIFY_CHUNK;
        if (!hal_nvm_read(offset + at, chunk, len)) {
            return false;
        }
        for (int32_t i = 0; i < len; ++i) {
            if (chunk[i] != g_nvm_words[at + i]) {
                return false;
            }
        }
    }
    return true;
}

servo_err_t nvm_block_save(const servo_params_t *p)
{
    const int32_t count = params_count();
    const int32_t n = nvm_block_words(count);
    if (!nvm_block_fits(n)) {
        return SERVO_E_CAPACITY;
    }
    /* The bank holding the newest valid block is never written. When a bank cannot be read,
     * which one that is is unknown: refuse rather than risk overwriting it. */
    int32_t newest = -1;
    uint16_t newest_seq = 0u;
    for (int32_t b = 0; b < NVM_BLOCK_BANKS; ++b) {
        uint16_t s = 0u;
        servo_err_t why = SERVO_OK;
        const nvm_bank_t st = nvm_bank_check(b, n, &g_nvm_cand, &s, &why);
        if (st == NVM_BANK_BAD && why == SERVO_E_NVM) {
            return SERVO_E_NVM;
        }
        if (st == NVM_BANK_VALID && (newest < 0 || nvm_seq_newer(s, newest_seq))) {
            newest = b;
            newest_seq = s;
        }
    }
    const int32_t target = (newest < 0) ? 0 : 1 - newest;
    const uint16_t seq = (newest < 0) ? 1u : (uint16_t)(((uint32_t)newest_seq + 1u) & 0xFFFFu);

    g_nvm_words[0] = (uint16_t)NVM_BLOCK_MAGIC;
    g_nvm_words[1] = (uint16_t)NVM_BLOCK_VERSION;
    g_nvm_words[2] = (uint16_t)count;
    g_nvm_words[NVM_BLOCK_SEQ_WORD] = seq;
    for (int32_t i = 0; i < count; ++i) {
        const uint32_t bits = params_get_bits(p, i);
        g_nvm_words[NVM_BLOCK_HEADER + 2 * i] = (uint16_t)(bits & 0xFFFFu);
        g_nvm_words[NVM_BLOCK_HEADER + 2 * i + 1] = (uint16_t)(bits >> 16);
    }
    const uint32_t crc = nvm_block_crc32(g_nvm_words, n - 2);
    g_nvm_words[n - 2] = (uint16_t)(crc & 0xFFFFu);
    g_nvm_words[n - 1] = (uint16_t)(crc >> 16);
    const int32_t offset = nvm_bank_offset(target);
    if (!hal_nvm_write(offset, g_nvm_words, n) || !nvm_block_verify(offset, n)) {
        return SERVO_E_NVM;
    }
    return SERVO_OK;
}

nvm_block_status_t nvm_block_load(servo_params_t *out, servo_err_t *reason)
{
    *reason = SERVO_OK;
    const int32_t n = nvm_block_words(params_count());
    if (!nvm_block_fits(n)) {
        *reason = SERVO_E_CAPACITY;
        return NVM_BLOCK_BAD;
    }
    nvm_bank_t st[NVM_BLOCK_BANKS];
    uint16_t seq[NVM_BLOCK_BANKS];
    servo_err_t why[NVM_BLOCK_BANKS];
    int32_t newest = -1;
    for (int32_t b = 0; b < NVM_BLOCK_BANKS; ++b) {
        st[b] = nvm_bank_check(b, n, &g_nvm_cand, &seq[b], &why[b]);
        /* *out is written only once a valid bank exists, i.e. when the result is LOADED. */
        if (st[b] == NVM_BANK_VALID && (newest < 0 || nvm_seq_newer(seq[b], seq[newest]))) {
            *out = g_nvm_cand;
            newest = b;
        }
    }
    if (newest >= 0) {
        return NVM_BLOCK_LOADED;
    }
    if (st[0] == NVM_BANK_BLANK && st[1] == NVM_BANK_BLANK) {
        return NVM_BLOCK_BLANK;
    }
    /* No valid bank, at least one not blank: the reason of the newest-looking corrupt one. */
    int32_t bad = (st[0] == NVM_BANK_BAD) ? 0 : 1;
    if (st[0] == NVM_BANK_BAD && st[1] == NVM_BANK_BAD && nvm_seq_newer(seq[1], seq[0])) {
        bad = 1;
    }
    *reason = why[bad];
    return NVM_BLOCK_BAD;
}
