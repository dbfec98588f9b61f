/* SPDX-License-Identifier: MIT */
/**
 * @file nvm_image.h
 * @brief hal_nvm.h over flash kept as a RAM image: NVM_IMAGE_REGIONS regions of
 *        NVM_IMAGE_REGION_WORDS words (one per parameter bank, each in a flash page or sector
 *        of its own, so erasing one never touches the other: the two-bank rule of nvm_block.h).
 *        Reads come from the image; a write updates the image, then asks the port to rewrite
 *        each region it touches. The port provides the flash side as two link-time hooks
 *        (nvm_image_port_load, nvm_image_port_rewrite) and calls nvm_image_init at boot; this
 *        module defines hal_nvm_size_words, hal_nvm_read and hal_nvm_write. Background context
 *        only (the drive refuses SAVE while enabled: a rewrite may stall the CPU).
 */
#ifndef BOARD_COMMON_NVM_IMAGE_H
#define BOARD_COMMON_NVM_IMAGE_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Words per region: one parameter bank (nvm_block.c's banks at words 0 and 128). */
#define NVM_IMAGE_REGION_WORDS 128
/** Regions: the two banks. */
#define NVM_IMAGE_REGIONS 2
/** hal_nvm_size_words. */
#define NVM_IMAGE_WORDS (NVM_IMAGE_REGION_WORDS * NVM_IMAGE_REGIONS)

/** Load every region from flash into the image (nvm_image_port_load). Boot, from the port's
 *  board_nvm_init. */
void nvm_image_init(void);

/**
 * Port hook: copy region (0..NVM_IMAGE_REGIONS - 1) from flash into words[0..n_words - 1].
 * Defined by the port. Boot and background context.
 */
void nvm_image_port_load(int32_t region, uint16_t *words, int32_t n_words);

/**
 * Port hook: erase region's page or sector and program words[0..n_words - 1] into it (the image
 * of that region, already updated), serving the watchdog as it goes; true when the flash now
 * holds them. The port may rewrite words so that the image follows what the flash holds
 * (nvm_image_port_load after programming, or after a failure). Defined by the port.
 * Background context.
 */
bool nvm_image_port_rewrite(int32_t region, uint16_t *words, int32_t n_words);

#ifdef __cplusplus
}
#endif

#endif /* BOARD_COMMON_NVM_IMAGE_H */
