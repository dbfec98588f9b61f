/* SPDX-License-Identifier: MIT */
/* The F28379D address space of the port's host tests and its DCAN message-object model
 * (f28_host_regs.h says what is modelled and from where). */
#include "f28_host_regs.h"

#include <stdbool.h>
#include <string.h>

#include "board_f28379d/f28379d_regs.h"

uint16_t f28_host_mem[F28_HOST_MEM_WORDS] __attribute__((aligned(8)));
f28_dcan_model_t f28_dcan;
volatile uint16_t f28_shim_ier;
volatile uint16_t f28_shim_ifr;
uint16_t RamfuncsLoadStart[1]; /* RamfuncsLoadEnd = RamfuncsLoadStart (--defsym): nothing to copy */
uint16_t RamfuncsRunStart[1];

#define CAN_WINDOW_WORDS 0x0200u
#define CMD_DONE UINT32_C(0x80000000)  /* a reserved IFxCMD bit: the model has done this transfer */
#define MCTL_INTPND UINT32_C(0x2000)
#define MCTL_CONFIG UINT32_C(0x1E80)   /* UMask, TxIE, RxIE, RmtEn, EoB: MsgVal = 0 to change */
#define STD_ID(arb) (((arb) >> CAN_IFARB_STD_SHIFT) & UINT32_C(0x7FF))

/* A register's word without going through the model (the model's own accesses). */
static uint32_t *raw32(uint32_t ofs) { return (uint32_t *)(void *)&f28_host_mem[CANA_BASE + ofs]; }

void f28_host_regs_reset(void)
{
    memset(f28_host_mem, 0, sizeof f28_host_mem);
    memset(&f28_dcan, 0, sizeof f28_dcan);
}

uint32_t f28_dcan_obj_id(uint16_t obj) { return STD_ID(f28_dcan.obj[obj].arb); }

uint16_t f28_dcan_receive(uint32_t id, uint16_t dlc, const uint16_t data[8])
{
    for (uint16_t n = 1u; n <= F28_DCAN_OBJECTS; ++n) {
        f28_dcan_obj_t *o = &f28_dcan.obj[n];
        if ((o->arb & CAN_IFARB_MSGVAL) == 0u || (o->arb & CAN_IFARB_DIR) != 0u || (o->arb & UINT32_C(0x40000000)) != 0u) {
            continue; /* invalid, transmit, or extended */
        }
        const uint32_t m = ((o->mctl & CAN_IFMCTL_UMASK) != 0u) ? ((o->msk >> CAN_IFARB_STD_SHIFT) & 0x7FFu) : 0x7FFu;
        if ((id & m) != (STD_ID(o->arb) & m)) {
            continue;
        }
        if ((o->mctl & CAN_IFMCTL_NEWDAT) != 0u) {
            if ((o->mctl & CAN_IFMCTL_EOB) == 0u) {
                continue; /* a FIFO member still full: the next one */
            }
            f28_dcan.lost += 1u; /* the FIFO's last object is overwritten (MsgLst) */
        }
        o->arb = (o->arb & ~(UINT32_C(0x7FF) << CAN_IFARB_STD_SHIFT)) | ((id & 0x7FFu) << CAN_IFARB_STD_SHIFT);
        o->mctl = (o->mctl & ~UINT32_C(0xF)) | (dlc & 0xFu) | CAN_IFMCTL_NEWDAT;
        o->data = 0u;
        o->datb = 0u;
        for (uint16_t i = 0u; i < 4u; ++i) {
            o->data |= (uint32_t)(data[i] & 0xFFu) << (8u * i);
            o->datb |= (uint32_t)(data[4u + i] & 0xFFu) << (8u * i);
        }
        return n;
    }
    f28_dcan.lost += 1u;
    return 0u;
}

static void dcan_transfer(uint32_t cmd_ofs)
{
    const uint32_t cmd = *raw32(cmd_ofs);
    const uint32_t n = cmd & 0xFFu;
    if ((cmd & CMD_DONE) != 0u || n == 0u) {
        return;
    }
    *raw32(cmd_ofs) = cmd | CMD_DONE; /* Busy reads 0: the transfer is done */
    if (n > F28_DCAN_OBJECTS) {
        return;
    }
    uint32_t *msk = raw32(cmd_ofs + 4u);
    uint32_t *arb = raw32(cmd_ofs + 8u);
    uint32_t *mctl = raw32(cmd_ofs + 12u);
    uint32_t *data = raw32(cmd_ofs + 16u);
    uint32_t *datb = raw32(cmd_ofs + 20u);
    f28_dcan_obj_t *o = &f28_dcan.obj[n];
    if ((cmd & CAN_IFCMD_DIR) != 0u) {
        const bool running = (*raw32(CAN_CTL_OFS) & CAN_CTL_INIT) == 0u;
        if (running && (o->arb & CAN_IFARB_MSGVAL) != 0u &&
            (((cmd & CAN_IFCMD_MASK) != 0u && *msk != o->msk) ||
             ((cmd & CAN_IFCMD_CONTROL) != 0u && ((*mctl ^ o->mctl) & MCTL_CONFIG) != 0u) ||
             ((cmd & CAN_IFCMD_ARB) != 0u && ((*arb ^ o->arb) & CAN_IFARB_DIR) != 0u))) {
            f28_dcan.violations += 1u;
        }
        if ((cmd & CAN_IFCMD_MASK) != 0u) {
            o->msk = *msk;
        }
        if ((cmd & CAN_IFCMD_ARB) != 0u) {
            o->arb = *arb;
        }
        if ((cmd & CAN_IFCMD_CONTROL) != 0u) {
            o->mctl = *mctl & 0xFFFFu; /* NewDat as written */
        }
        if ((cmd & CAN_IFCMD_DATA_A) != 0u) {
            o->data = *data;
        }
        if ((cmd & CAN_IFCMD_DATA_B) != 0u) {
            o->datb = *datb;
        }
        if ((o->arb & CAN_IFARB_DIR) != 0u && (o->mctl & CAN_IFMCTL_TXRQST) != 0u) {
            const uint32_t k = f28_dcan.tx_count % F28_DCAN_TX_LOG;
            f28_dcan.tx_id[k] = STD_ID(o->arb);
            f28_dcan.tx_data0[k] = (uint16_t)(o->data & 0xFFu);
            f28_dcan.tx_count += 1u;
            o->mctl &= ~(uint32_t)CAN_IFMCTL_TXRQST; /* sent */
        } else if (n >= 2u) {
            f28_dcan.rx_writes += 1u;
            if (f28_dcan.deliver_at_rx_write != 0u && f28_dcan.rx_writes == f28_dcan.deliver_at_rx_write) {
                f28_dcan.delivered_obj = f28_dcan_receive(f28_dcan.deliver_id, f28_dcan.deliver_dlc, f28_dcan.deliver_data);
            }
        }
        return;
    }
    if ((cmd & CAN_IFCMD_MASK) != 0u) {
        *msk = o->msk;
    }
    if ((cmd & CAN_IFCMD_ARB) != 0u) {
        *arb = o->arb;
    }
    if ((cmd & CAN_IFCMD_CONTROL) != 0u) {
        *mctl = o->mctl;
    }
    if ((cmd & CAN_IFCMD_DATA_A) != 0u) {
        *data = o->data;
    }
    if ((cmd & CAN_IFCMD_DATA_B) != 0u) {
        *datb = o->datb;
    }
    if ((cmd & CAN_IFCMD_TXRQST) != 0u) {
        o->mctl &= ~(uint32_t)CAN_IFMCTL_NEWDAT; /* a read with NewDat set clears it */
    }
    if ((cmd & CAN_IFCMD_CLRINTPND) != 0u) {
        o->mctl &= ~MCTL_INTPND;
    }
    f28_dcan.reads += 1u;
    if (f28_dcan.deliver_at_read != 0u && f28_dcan.reads == f28_dcan.deliver_at_read) {
        f28_dcan.delivered_obj = f28_dcan_receive(f28_dcan.deliver_id, f28_dcan.deliver_dlc, f28_dcan.deliver_data);
    }
}

/* Everything the controller does on its own between two accesses. */
static void dcan_step(void)
{
    uint32_t *ctl = raw32(CAN_CTL_OFS);
    if ((*ctl & CAN_CTL_SWR) != 0u) {
        *ctl &= ~CAN_CTL_SWR; /* the software reset completes at once */
    }
    uint32_t *ram = raw32(CAN_RAM_INIT_OFS);
    if ((*ram & CAN_RAM_INIT_START) != 0u) {
        memset(f28_dcan.obj, 0, sizeof f28_dcan.obj);
        *ram = (*ram & ~CAN_RAM_INIT_START) | CAN_RAM_INIT_DONE;
    }
    dcan_transfer(CAN_IF1CMD_OFS);
    dcan_transfer(CAN_IF2CMD_OFS);
    uint32_t nd = 0u;
    for (uint32_t n = 1u; n <= F28_DCAN_OBJECTS; ++n) {
        if ((f28_dcan.obj[n].mctl & CAN_IFMCTL_NEWDAT) != 0u) {
            nd |= UINT32_C(1) << (n - 1u);
        }
    }
    *raw32(CAN_NDAT_21_OFS) = nd;
}

volatile uint32_t *f28_host_reg32(uint32_t addr)
{
    if (addr >= CANA_BASE && addr < CANA_BASE + CAN_WINDOW_WORDS) {
        dcan_step();
    }
    return (volatile uint32_t *)(void *)&f28_host_mem[addr];
}
