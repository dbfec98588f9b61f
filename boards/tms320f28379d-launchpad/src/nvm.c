/* SPDX-License-Identifier: MIT */
/*
 * hal_nvm.h: 256 words in two flash regions of 128 words, one per parameter bank, each in its
 * own flash sector (bank 0: sector M at 0x0BC000, bank 1: sector N at 0x0BE000), so that erasing
 * one bank's sector never touches the other bank (the two-bank rule of nvm_block.h).
 *
 * Reads come from a RAM image loaded from flash at boot (boards/common's nvm_image.c, which
 * defines the hal_nvm_* functions). A write updates the image and then nvm_image_port_rewrite
 * below reprograms each region it touches through board_flash_program (nvm_f021.c, TI's F021 flash
 * API, built with -DSERVO_F021_API=ON). Without the flash API the image alone holds the data:
 * a SAVE then lasts until the next reset. UNVERIFIED: neither path has run on a device.
 */
#include "board_common/nvm_image.h"
#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"

static const uint32_t k_region_addr[NVM_IMAGE_REGIONS] = {UINT32_C(0x000BC000), UINT32_C(0x000BE000)};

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

void nvm_image_port_load(int32_t region, uint16_t *words, int32_t n_words)
{
    for (int32_t i = 0; i < n_words; ++i) {
        words[i] = F28_REG16(k_region_addr[region] + (uint32_t)i);
    }
}

bool nvm_image_port_rewrite(int32_t region, uint16_t *words, int32_t n_words)
{
    bool ok = true;
    board_watchdog_kick();
    if (!board_flash_program(k_region_addr[region], words, n_words)) {
        nvm_image_port_load(region, words, n_words); /* the image follows what the flash now holds */
        ok = false;
    }
    board_watchdog_kick();
    return ok;
}

void board_nvm_init(void)
{
    nvm_image_init();
}
