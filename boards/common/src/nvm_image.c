/* SPDX-License-Identifier: MIT */
/*
 * hal_nvm.h on a RAM image of the flash regions (nvm_image.h): range checks, the image, and
 * which regions a write touches; the port's hooks do the flash. Background context only.
 */
#include "board_common/nvm_image.h"

#include "hal/hal_nvm.h"

static uint16_t g_image[NVM_IMAGE_WORDS];

void nvm_image_init(void)
{
    for (int32_t r = 0; r < NVM_IMAGE_REGIONS; ++r) {
        nvm_image_port_load(r, &g_image[r * NVM_IMAGE_REGION_WORDS], NVM_IMAGE_REGION_WORDS);
    }
}

int32_t hal_nvm_size_words(void)
{
    return NVM_IMAGE_WORDS;
}

bool hal_nvm_read(int32_t offset_words, uint16_t *dst, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words > NVM_IMAGE_WORDS - n) {
        return false;
    }
    for (int32_t i = 0; i < n; ++i) {
        dst[i] = g_image[offset_words + i];
    }
    return true;
}

bool hal_nvm_write(int32_t offset_words, const uint16_t *src, int32_t n)
{
    if (offset_words < 0 || n < 0 || offset_words > NVM_IMAGE_WORDS - n) {
        return false;
    }
    if (n == 0) {
        return true;
    }
    for (int32_t i = 0; i < n; ++i) {
        g_image[offset_words + i] = src[i];
    }
    bool ok = true;
    const int32_t first = offset_words / NVM_IMAGE_REGION_WORDS;
    const int32_t last = (offset_words + n - 1) / NVM_IMAGE_REGION_WORDS;
    for (int32_t r = first; r <= last; ++r) {
        if (!nvm_image_port_rewrite(r, &g_image[r * NVM_IMAGE_REGION_WORDS], NVM_IMAGE_REGION_WORDS)) {
            ok = false;
        }
    }
    return ok;
}
