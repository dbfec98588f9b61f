/* SPDX-License-Identifier: MIT */
/**
 * @file wire.h
 * @brief Little-endian packing of integers and IEEE-754 floats into byte arrays held one byte
 *        per uint16_t (C28x: 16-bit char), with shifts and masks only.
 */
#ifndef SERVO_APP_WIRE_H
#define SERVO_APP_WIRE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The bit pattern of a float (IEEE-754 binary32). Any context. */
uint32_t wire_f32_bits(float x);

/** The float whose bit pattern is bits. Any context. */
float wire_bits_f32(uint32_t bits);

/** Store the low `bytes` (1..4) bytes of v at b[at..], least significant first. Any context. */
void wire_put_uint(uint16_t *b, int32_t at, int32_t bytes, uint32_t v);

/** Read `bytes` (1..4) bytes at b[at..], least significant first (each masked to 8 bits). Any context. */
uint32_t wire_get_uint(const uint16_t *b, int32_t at, int32_t bytes);

/** Store a float as 4 little-endian bytes. Any context. */
void wire_put_f32(uint16_t *b, int32_t at, float x);

/** Read a float from 4 little-endian bytes (may be NaN/Inf: callers check). Any context. */
float wire_get_f32(const uint16_t *b, int32_t at);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_WIRE_H */
