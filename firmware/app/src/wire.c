/* SPDX-License-Identifier: MIT */
#include "servo/app/wire.h"

/* A union is the C99/C11-defined way to reinterpret bits (no aliasing violation, no memcpy). */
typedef union {
    float f;
    uint32_t u;
} wire_pun_t;

uint32_t wire_f32_bits(float x)
{
    wire_pun_t p;
    p.f = x;
    return p.u;
}

float wire_bits_f32(uint32_t bits)
{
    wire_pun_t p;
    p.u = bits;
    return p.f;
}

void wire_put_uint(uint16_t *b, int32_t at, int32_t bytes, uint32_t v)
{
    for (int32_t i = 0; i < bytes && i < 4; ++i) {
        b[at + i] = (uint16_t)((v >> (8u * (uint32_t)i)) & 0xFFu);
    }
}

uint32_t wire_get_uint(const uint16_t *b, int32_t at, int32_t bytes)
{
    uint32_t v = 0u;
    for (int32_t i = 0; i < bytes && i < 4; ++i) {
        v |= ((uint32_t)b[at + i] & 0xFFu) << (8u * (uint32_t)i);
    }
    return v;
}

void wire_put_f32(uint16_t *b, int32_t at, float x)
{
    wire_put_uint(b, at, 4, wire_f32_bits(x));
}

float wire_get_f32(const uint16_t *b, int32_t at)
{
    return wire_bits_f32(wire_get_uint(b, at, 4));
}
