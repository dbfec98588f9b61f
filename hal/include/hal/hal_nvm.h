/* SPDX-License-Identifier: MIT */
/**
 * @file hal_nvm.h
 * @brief Non-volatile storage for the parameter block, addressed in 16-bit words (the C28x
 *        flash word). Erased storage reads 0xFFFF. Background context only: a write may stall
 *        the CPU (on C2000 the flash routines run from RAM), so callers refuse it while enabled.
 */
#ifndef HAL_NVM_H
#define HAL_NVM_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Words available to the parameter block. Background context. */
int32_t hal_nvm_size_words(void);

/** Read n words at word offset into dst; false on a device error or out of range. Background context. */
bool hal_nvm_read(int32_t offset_words, uint16_t *dst, int32_t n);

/** Erase and write n words at offset; false on a device error or out of range. Background context. */
bool hal_nvm_write(int32_t offset_words, const uint16_t *src, int32_t n);

#ifdef __cplusplus
}
#endif

#endif /* HAL_NVM_H */
