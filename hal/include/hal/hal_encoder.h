/* SPDX-License-Identifier: MIT */
/**
 * @file hal_encoder.h
 * @brief Linear encoder (RENISHAW-style incremental scale read by a quadrature counter).
 */
#ifndef HAL_ENCODER_H
#define HAL_ENCODER_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Encoder status as the interface reports it. */
typedef enum {
    HAL_ENCODER_OK = 0,    /**< counts are valid */
    HAL_ENCODER_ERROR = 1  /**< signal lost, quadrature error or reader alarm: counts invalid */
} hal_encoder_status_t;

/** Latch the position counter into *counts and return its status. Interrupt context. */
hal_encoder_status_t hal_encoder_read(int32_t *counts);

#ifdef __cplusplus
}
#endif

#endif /* HAL_ENCODER_H */
