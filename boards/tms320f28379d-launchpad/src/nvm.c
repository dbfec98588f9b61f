/* SPDX-License-Identifier: MIT */
/*
 * hal_nvm.h: 256 words in two flash regions of 128 words, one per parameter bank, each in its
 * own flash sector (bank 0: sector M at 0x0BC000, bank 1: sector N at 0x0BE000), so that erasing
 * one bank's sector never touches the other bank (the two-bank rule of nvm_block.h).
 *
 * Reads come from a RAM image loaded from flash at boot. A write updates the image and then
 * reprograms each region it touches through board_flash_program (nvm_f021.c, TI's F021 flash
 * API, built with -DSERVO_F021_API=ON). Without the flash API the image alone holds the data:
 * a SAVE then lasts until the next reset. UNVERIFIED: neither path has run on a device.
 */
#include "hal/hal_nvm.h"

#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"

#define NVM_REGION_WORDS 128
#define NVM_REGIONS 2
#define NVM_WORDS (NVM_REGION_WORDS * NVM_REGIONS)

static const uint32_t k_region_addr[NVM_REGIONS] = {UINT32_C(0x000BC000), UINT32_C(0x000BE000)};
static uint16_t g_image[NVM_WORDS];

bool board_flash_program(uint32_t sector_addr, const uint16_t *words, int32_t n);

#if !defined(SERVO_F021_API)
/* No flash API linked: keep the RAM image only (documented; the SAVE is volatile). */
bool board_flash_program(uint32_t sector_addr, const uint16_t *words, int32_t n)
{
    (void)sector_addr;
    (void)words;
    (void)n;
    return true;
}
#endif

static void nvm_load_region(int32_t r)
{
    for (int32_t i = 0; i < NVM_REGION_WORDS; ++i) {
        g_image[r * NVM_REGION_WORDS + i] = F28_REG16(k_region_addr[r] + (uint32_t)i);
    }
}

void board_nvm_init(void)
{
    for (int32_t r = 0; r < NVM_REGIONS; ++r) {
        nvm_load_region(r);
    }
}

int32_t hal_nvm_size_words(void)
{
    return NVM_WORDS;
}

bool hal_nvm_read(int32_t offset_words, uint16_t *dst, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words > NVM_WORDS - n) {
        return false;
    }
    for (int32_t i = 0; i < n; ++i) {
        dst[i] = g_image[offset_words + i];
    }
    return true;
}

bool hal_nvm_write(int32_t offset_words, const uint16_t *src, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words > NVM_WORDS - n) {
        return false;
    }
    if (n == 0) {
        return true;
    }
    for (int32_t i = 0; i < n; ++i) {
        g_image[offset_words + i] = src[i];
    }
    bool ok = true;
    const int32_t first = offset_words / NVM_REGION_WORDS;
    const int32_t last = (offset_words + n - 1) / NVM_REGION_WORDS;
    for (int32_t r = first; r <= last; ++r) {
        board_watchdog_kick();
        if (!board_flash_program(k_region_addr[r], &g_image[r * NVM_REGION_WORDS], NVM_REGION_WORDS)) {
            nvm_load_region(r); /* the image follows what the flash now holds */
            ok = false;
        }
        board_watchdog_kick();
    }
    return ok;
}
