/* SPDX-License-Identifier: MIT */
#include "servo/app/nvm_block.h"

#include <stddef.h>

#include "hal/hal_nvm.h"

#define NVM_BLOCK_HEADER 4
#define NVM_BLOCK_ERASED 0xFFFFu


/* Static: the block is too large for a C28x stack frame and is only used from background. */
static uint16_t g_nvm_words[NVM_BLOCK_WORDS_MAX];

uint32_t nvm_block_crc32(const uint16_t *words, int32_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    for (int32_t i = 0; i < n; ++i) {
        for (int32_t half = 0; half < 2; ++half) {
            crc ^= ((uint32_t)words[i] >> (8 * half)) & 0xFFu;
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

servo_err_t nvm_block_save(const servo_params_t *p)
{
    const int32_t count = params_count();
    const int32_t n = nvm_block_words(count);
    if (n > NVM_BLOCK_WORDS_MAX || n > hal_nvm_size_words()) {
        return SERVO_E_CAPACITY;
    }
    g_nvm_words[0] = (uint16_t)NVM_BLOCK_MAGIC;
    g_nvm_words[1] = (uint16_t)NVM_BLOCK_VERSION;
    g_nvm_words[2] = (uint16_t)count;
    g_nvm_words[3] = 0u;
    for (int32_t i = 0; i < count; ++i) {
        const uint32_t bits = params_get_bits(p, i);
        g_nvm_words[NVM_BLOCK_HEADER + 2 * i] = (uint16_t)(bits & 0xFFFFu);
        g_nvm_words[NVM_BLOCK_HEADER + 2 * i + 1] = (uint16_t)(bits >> 16);
    }
    const uint32_t crc = nvm_block_crc32(g_nvm_words, n - 2);
    g_nvm_words[n - 2] = (uint16_t)(crc & 0xFFFFu);
    g_nvm_words[n - 1] = (uint16_t)(crc >> 16);
    return hal_nvm_write(0, g_nvm_words, n) ? SERVO_OK : SERVO_E_NVM;
}

nvm_block_status_t nvm_block_load(servo_params_t *out, servo_err_t *reason)
{
    *reason = SERVO_OK;
    const int32_t count = params_count();
    const int32_t n = nvm_block_words(count);
    if (n > NVM_BLOCK_WORDS_MAX || n > hal_nvm_size_words() || !hal_nvm_read(0, g_nvm_words, NVM_BLOCK_HEADER)) {
        *reason = SERVO_E_NVM;
        return NVM_BLOCK_BAD;
    }
    if (g_nvm_words[0] == NVM_BLOCK_ERASED && g_nvm_words[1] == NVM_BLOCK_ERASED &&
        g_nvm_words[2] == NVM_BLOCK_ERASED && g_nvm_words[3] == NVM_BLOCK_ERASED) {
        return NVM_BLOCK_BLANK;
    }
    if (g_nvm_words[0] != NVM_BLOCK_MAGIC) {
        *reason = SERVO_E_CRC; /* not a block of ours: corrupt header */
        return NVM_BLOCK_BAD;
    }
    if (g_nvm_words[1] != NVM_BLOCK_VERSION || (int32_t)g_nvm_words[2] != count) {
        *reason = SERVO_E_VERSION;
        return NVM_BLOCK_BAD;
    }
    if (!hal_nvm_read(0, g_nvm_words, n)) {
        *reason = SERVO_E_NVM;
        return NVM_BLOCK_BAD;
    }
    const uint32_t crc = (uint32_t)g_nvm_words[n - 2] | ((uint32_t)g_nvm_words[n - 1] << 16);
    if (crc != nvm_block_crc32(g_nvm_words, n - 2)) {
        *reason = SERVO_E_CRC;
        return NVM_BLOCK_BAD;
    }
    servo_params_t cand;
    params_defaults(&cand);
    for (int32_t i = 0; i < count; ++i) {
        const uint32_t bits = (uint32_t)g_nvm_words[NVM_BLOCK_HEADER + 2 * i] |
                              ((uint32_t)g_nvm_words[NVM_BLOCK_HEADER + 2 * i + 1] << 16);
        const servo_err_t err = params_set_bits(&cand, i, bits);
        if (err != SERVO_OK) {
            *reason = err;
            return NVM_BLOCK_BAD;
        }
    }
    const servo_err_t err = params_check(&cand);
    if (err != SERVO_OK) {
        *reason = err;
        return NVM_BLOCK_BAD;
    }
    *out = cand;
    return NVM_BLOCK_LOADED;
}
