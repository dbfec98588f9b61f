/* SPDX-License-Identifier: MIT */
/*
 * hal_nvm.h for the board template: boards/common's nvm_image defines hal_nvm_size_words,
 * hal_nvm_read and hal_nvm_write over a RAM image of two 128-word regions; the port gives the
 * flash side as the two hooks below. Put each region in a flash page or sector of its own.
 * Background context (boot for the first load).
 */
#include "board_common/nvm_image.h"
#include "board_template/board.h"

/* PORT: each region's flash address; here its offset in the stand-in. */
static const int32_t k_region_word[NVM_IMAGE_REGIONS] = {0, NVM_IMAGE_REGION_WORDS};

/* Boot context. */
void board_nvm_init(void)
{
    for (int32_t i = 0; i < NVM_IMAGE_WORDS; ++i) {
        g_template_regs.flash[i] = 0xFFFFu; /* PORT: delete (the flash is what it is) */
    }
    nvm_image_init();
}

/* PORT: read the region's words from flash (mind the bus width and the byte order). */
void nvm_image_port_load(int32_t region, uint16_t *words, int32_t n_words)
{
    for (int32_t i = 0; i < n_words; ++i) {
        words[i] = g_template_regs.flash[k_region_word[region] + i];
    }
}

/* PORT: unlock, erase the region's page or sector, program the words in the flash's step
 * (a double word on the STM32G4), wait with a bounded loop, check the error flags, lock; serve
 * the watchdog around the erase. On failure reload the image from flash. */
bool nvm_image_port_rewrite(int32_t region, uint16_t *words, int32_t n_words)
{
    if (g_template_regs.flash_fail) {
        g_template_regs.flash_fail = false;
        nvm_image_port_load(region, words, n_words); /* the image follows what the flash holds */
        return false;
    }
    for (int32_t i = 0; i < n_words; ++i) {
        g_template_regs.flash[k_region_word[region] + i] = words[i];
    }
    return true;
}
