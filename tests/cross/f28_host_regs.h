/* SPDX-License-Identifier: MIT */
/*
 * The TMS320F28379D's address space for the port's host tests (F28_HOST_REGS): an array of
 * 16-bit words, and behind F28_REG32 a small model of DCAN A's message objects, so a test can
 * check what the port does to frames the controller holds. Everything else is plain memory.
 *
 * The model (SPRUHM8 DCAN chapter, "Message Interface Register Sets" and "Message Object"; the
 * same as Bosch's D_CAN): 32 message objects of Msk/Arb/MCtl/Data; a write of IFxCMD transfers
 * the selected parts (Mask, Arb, Control, Data A/B) between the IFx registers and the object
 * named in bits 7:0, in the direction of bit 23 (1 = to the object); a read with TxRqst/NewDat
 * (bit 18) clears the object's NewDat. CAN_NDAT_21 shows the NewDat bits. The transfer happens
 * at the next 32-bit access (the port waits on IFxCMD.Busy after each write, which is that
 * access); Busy always reads 0. f28_dcan_receive plays the message handler: a standard data
 * frame is stored in the lowest-numbered valid receive object whose filter accepts it and whose
 * NewDat is 0. Changing Msk, UMask, EoB or Dir of an object while its MsgVal is 1 outside Init
 * is counted as a violation of the manual's rule ("MsgVal must be reset before ...").
 */
#ifndef F28_HOST_REGS_H
#define F28_HOST_REGS_H

#include <stdint.h>

#define F28_HOST_MEM_WORDS 0xC0000u
#define F28_DCAN_OBJECTS 32u
#define F28_DCAN_TX_LOG 64u

extern uint16_t f28_host_mem[];

typedef struct {
    uint32_t msk, arb, mctl, data, datb;
} f28_dcan_obj_t;

typedef struct {
    f28_dcan_obj_t obj[F28_DCAN_OBJECTS + 1u]; /* [1..32] */
    uint32_t rx_writes;       /* IF1/IF2 write transfers to a receive object (objects 2..32) */
    uint32_t reads;           /* read transfers */
    uint32_t violations;      /* Msk/UMask/EoB/Dir changed on a valid object outside Init */
    uint32_t lost;            /* frames no object could take */
    /* One frame the "bus" delivers when the reads counter reaches deliver_at_read, or the
     * rx_writes counter deliver_at_rx_write (0 = none): a frame arriving while the port is busy
     * reading the ones before it, or reprogramming the objects. */
    uint32_t deliver_at_read;
    uint32_t deliver_at_rx_write;
    uint32_t deliver_id;
    uint16_t deliver_dlc;
    uint16_t deliver_data[8];
    uint16_t delivered_obj;   /* where it went (0 = lost) */
    /* Frames the port handed to a transmit object (TxRqst set by a write transfer): they go out
     * at once (CAN_TXRQ_21 is plain memory, 0 unless a test sets it). The last F28_DCAN_TX_LOG. */
    uint32_t tx_count;
    uint32_t tx_id[F28_DCAN_TX_LOG];
    uint16_t tx_data0[F28_DCAN_TX_LOG];   /* first data byte (a REPLY's command) */
} f28_dcan_model_t;

extern f28_dcan_model_t f28_dcan;

/** Back to reset: memory zero, the objects empty, counters cleared. */
void f28_host_regs_reset(void);

/** The message handler storing one received standard data frame: the object used, 0 if lost. */
uint16_t f28_dcan_receive(uint32_t id, uint16_t dlc, const uint16_t data[8]);

/** The 11-bit identifier an object holds (its Arb ID[28:18]). */
uint32_t f28_dcan_obj_id(uint16_t obj);

#endif /* F28_HOST_REGS_H */
