/* SPDX-License-Identifier: MIT */
/*
 * Fuzz target: the parameter-block loader (nvm_block.c) on arbitrary NVM images, both banks, through
 * a tiny NVM HAL over the input (this file is the only hal_nvm.h implementation linked).
 *
 *   byte 0: flags: bit 0 fix bank 0's header (magic, version, count), bit 1 bank 1's, bit 2 fix bank
 *           0's CRC, bit 3 bank 1's (so the fuzzer reaches the values and the sequence numbers),
 *           bit 4 reads of bank 1 fail, bit 5 writes fail, bit 6 the device is smaller (150 words:
 *           bank 1 does not fit), bit 7 save then load again
 *   then the image, little-endian 16-bit words from word 0 (missing words read erased, 0xFFFF).
 *
 * Checked (abort() on a violation): no crash, leak or UB; LOADED gives a set params_check accepts,
 * BLANK only for two erased banks, BAD with a non-zero reason; the loader reads only (the image is
 * unchanged); with bit 7, SAVE of the loaded (or default) set either fails with SERVO_E_NVM /
 * SERVO_E_CAPACITY or leaves the newest valid bank untouched and a load then returns exactly the
 * saved set.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hal/hal_nvm.h"
#include "servo/app/nvm_block.h"
#include "servo/app/params.h"

#define NVM_WORDS 256

static uint16_t g_img[NVM_WORDS];
static int32_t g_size = NVM_WORDS;
static int g_read_fail_bank1, g_write_fail;
static int32_t g_writes;

#define FUZZ_CHECK(cond, ...)                                             \
    do {                                                                  \
        if (!(cond)) {                                                    \
            fprintf(stderr, "fuzz_nvm: invariant failed: %s: ", #cond);   \
            fprintf(stderr, __VA_ARGS__);                                 \
            fprintf(stderr, "\n");                                        \
            abort();                                                      \
        }                                                                 \
    } while (0)

int32_t hal_nvm_size_words(void) { return g_size; }

bool hal_nvm_read(int32_t offset_words, uint16_t *dst, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words + n > g_size) {
        return false;
    }
    if (g_read_fail_bank1 && offset_words + n > NVM_BLOCK_BANK1_OFFSET) {
        return false;
    }
    memcpy(dst, &g_img[offset_words], (size_t)n * sizeof *dst);
    return true;
}

bool hal_nvm_write(int32_t offset_words, const uint16_t *src, int32_t n)
{
    if (g_write_fail || offset_words < 0 || n < 0 || offset_words + n > g_size) {
        return false;
    }
    memcpy(&g_img[offset_words], src, (size_t)n * sizeof *src);
    ++g_writes;
    return true;
}

static void fix_bank(int32_t bank, int header, int crc)
{
    uint16_t *w = &g_img[bank == 0 ? 0 : NVM_BLOCK_BANK1_OFFSET];
    const int32_t n = 4 + 2 * params_count() + 2;
    if (header) {
        w[0] = NVM_BLOCK_MAGIC;
        w[1] = NVM_BLOCK_VERSION;
        w[2] = (uint16_t)params_count();
    }
    if (crc) {
        const uint32_t c = nvm_block_crc32(w, n - 2);
        w[n - 2] = (uint16_t)(c & 0xFFFFu);
        w[n - 1] = (uint16_t)(c >> 16);
    }
}

static int same_params(const servo_params_t *a, const servo_params_t *b)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        if (params_get_bits(a, i) != params_get_bits(b, i)) {
            return 0;
        }
    }
    return 1;
}

static int bank_erased(int32_t bank, int32_t n)
{
    const uint16_t *w = &g_img[bank == 0 ? 0 : NVM_BLOCK_BANK1_OFFSET];
    for (int32_t i = 0; i < n; ++i) {
        if (w[i] != 0xFFFFu) {
            return 0;
        }
    }
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t flags = size > 0 ? data[0] : 0u;
    for (int32_t i = 0; i < NVM_WORDS; ++i) {
        const size_t at = 1u + 2u * (size_t)i;
        g_img[i] = (at + 1 < size) ? (uint16_t)(data[at] | (data[at + 1] << 8)) : 0xFFFFu;
    }
    g_size = (flags & 0x40u) ? 150 : NVM_WORDS;
    g_read_fail_bank1 = (flags & 0x10u) != 0;
    g_write_fail = (flags & 0x20u) != 0;
    g_writes = 0;
    if (flags & 0x0Fu) {
        fix_bank(0, flags & 0x01u, flags & 0x04u);
        fix_bank(1, flags & 0x02u, flags & 0x08u);
    }
    const int32_t n = 4 + 2 * params_count() + 2;
    static uint16_t before[NVM_WORDS];
    memcpy(before, g_img, sizeof before);

    servo_params_t p;
    params_defaults(&p);
    servo_params_t loaded = p;
    servo_err_t reason = SERVO_OK;
    const nvm_block_status_t st = nvm_block_load(&loaded, &reason);
    FUZZ_CHECK(memcmp(before, g_img, sizeof before) == 0 && g_writes == 0, "the loader wrote");
    switch (st) {
    case NVM_BLOCK_LOADED:
        FUZZ_CHECK(reason == SERVO_OK && params_check(&loaded) == SERVO_OK, "loaded an invalid set (reason %d)",
                   (int)reason);
        break;
    case NVM_BLOCK_BLANK:
        FUZZ_CHECK(reason == SERVO_OK && bank_erased(0, n) && bank_erased(1, n) && same_params(&loaded, &p),
                   "blank but not erased, or the output was written");
        break;
    case NVM_BLOCK_BAD:
        FUZZ_CHECK(reason != SERVO_OK && same_params(&loaded, &p), "bad without a reason, or the output written");
        break;
    default:
        FUZZ_CHECK(0, "status %d", (int)st);
    }

    if (flags & 0x80u) {
        /* SAVE the defaults over the image, as a host restoring defaults then saving would. */
        servo_params_t saved;
        params_defaults(&saved);
        const servo_err_t err = nvm_block_save(&saved);
        if (err == SERVO_OK) {
            servo_params_t again;
            params_defaults(&again);
            servo_err_t why = SERVO_OK;
            const nvm_block_status_t st2 = nvm_block_load(&again, &why);
            FUZZ_CHECK(st2 == NVM_BLOCK_LOADED && same_params(&again, &saved), "save then load: status %d reason %d",
                       (int)st2, (int)why);
            /* The bank the save wrote; the other, holding the newest valid block if any, is untouched:
             * a power cut that corrupts the written bank boots what was loaded before. */
            int changed = 0, which = -1;
            for (int32_t b = 0; b < 2; ++b) {
                const int32_t off = b == 0 ? 0 : NVM_BLOCK_BANK1_OFFSET;
                if (memcmp(&before[off], &g_img[off], (size_t)n * sizeof g_img[0]) != 0) {
                    ++changed;
                    which = b;
                }
            }
            FUZZ_CHECK(changed <= 1, "SAVE wrote both banks");
            if (which >= 0 && st == NVM_BLOCK_LOADED) {
                g_img[(which == 0 ? 0 : NVM_BLOCK_BANK1_OFFSET) + 5] ^= 0x0100u;
                servo_params_t after_cut;
                params_defaults(&after_cut);
                const nvm_block_status_t st3 = nvm_block_load(&after_cut, &why);
                FUZZ_CHECK(st3 == NVM_BLOCK_LOADED && same_params(&after_cut, &loaded),
                           "the written bank corrupted: status %d, not the set loaded before", (int)st3);
            }
        } else {
            FUZZ_CHECK(err == SERVO_E_NVM || err == SERVO_E_CAPACITY, "save: reason %d", (int)err);
        }
    }
    return 0;
}
