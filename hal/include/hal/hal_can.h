/* SPDX-License-Identifier: MIT */
/**
 * @file hal_can.h
 * @brief Classic CAN 2.0A controller: 11-bit identifiers, up to 8 data bytes.
 *
 * Payload bytes are held one per uint16_t (each 0..255) because a C28x char is 16 bits;
 * fields are packed into them with shifts and masks, never by casting structs.
 */
#ifndef HAL_CAN_H
#define HAL_CAN_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** One classic CAN data frame. */
typedef struct {
    uint32_t id;       /**< 11-bit identifier (0..0x7FF) */
    uint16_t dlc;      /**< data length code, 0..8 */
    uint16_t data[8];  /**< data bytes, each 0..255 */
} hal_can_frame_t;

/** Queue a frame for transmission; false when the transmit queue is full. Background context. */
bool hal_can_send(const hal_can_frame_t *frame);

/** Take the oldest received frame that passed the filter; false when none. Background context. */
bool hal_can_receive(hal_can_frame_t *frame);

/** Accept only identifiers with (id & mask) == (match & mask). Background context. */
void hal_can_set_filter(uint32_t match, uint32_t mask);

/** True while the controller is bus-off. Background context. */
bool hal_can_bus_off(void);

#ifdef __cplusplus
}
#endif

#endif /* HAL_CAN_H */
