/* SPDX-License-Identifier: MIT */
/**
 * @file f28379d_regs.h
 * @brief The few TMS320F28379D (CPU1) registers this board uses: base addresses and offsets,
 *        in 16-bit words (the C28x address unit), named as TI's technical reference manual
 *        SPRUHM8 names them. Written for this port; not TI's header files.
 *
 * Sources (cited per group below; tests/cross/data/f28379d_offsets.txt repeats every pair with
 * its source, and cross.c2000_register_offsets compares this file with that list):
 *  - SPRUHM8 "TMS320F2837xD Dual-Core Microcontrollers Technical Reference Manual": the register
 *    summary tables of each module (CPUTIMER_REGS, PIE_CTRL_REGS, WD_REGS, CLK_CFG_REGS,
 *    CPU_SYS_REGS, FLASH_CTRL_REGS, GPIO_CTRL_REGS, GPIO_DATA_REGS, EQEP_REGS, DAC_REGS,
 *    CAN_REGS) and the memory map. The manual itself was not at hand while writing this file:
 *    the values were read from TI's C2000Ware, driverlib/f2837xd/driverlib/inc/hw_memmap.h and
 *    hw_<module>.h (generated from the same register database as SPRUHM8's tables), and the
 *    module layouts shared with other C28x devices were compared with the same tables in
 *    SPRUHM9 (F2807x) and SPRUIN7 (F28002x): EQEP_REGS, CPUTIMER_REGS, PIE_CTRL_REGS, CAN_REGS.
 *  - DCAN offsets are the manual's "Offset (x16)" column (word offsets).
 *
 * Access: F28_REG16 / F28_REG32 give an lvalue at a word address. On C28x a 32-bit register
 * must be accessed with one 32-bit access (the DCAN registers in particular).
 */
#ifndef BOARD_F28379D_REGS_H
#define BOARD_F28379D_REGS_H

#include <stdint.h>

#if defined(F28_HOST_REGS)
/* Host tests only (tests/cross/f28_host_regs.c): the address space is an array of words, a
 * 32-bit register two of them, low word first as on C28x (and on a little-endian host). Every
 * 32-bit access goes through f28_host_reg32, where the tests' model of DCAN A's message objects
 * does the interface transfers the port asked for before the access. */
extern uint16_t f28_host_mem[];
volatile uint32_t *f28_host_reg32(uint32_t addr);
#define F28_REG16(addr) (*(volatile uint16_t *)&f28_host_mem[(addr)])
#define F28_REG32(addr) (*f28_host_reg32(addr))
#else
#define F28_REG16(addr) (*(volatile uint16_t *)(uintptr_t)(addr))
#define F28_REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))
#endif

/* ---- Memory map (SPRUHM8 memory map; C2000Ware hw_memmap.h) ---- */
#define CPUTIMER0_BASE UINT32_C(0x00000C00)
#define CPUTIMER1_BASE UINT32_C(0x00000C08)
#define PIECTRL_BASE UINT32_C(0x00000CE0)
#define PIEVECTTABLE_BASE UINT32_C(0x00000D00)
#define EQEP1_BASE UINT32_C(0x00005100)
#define DACA_BASE UINT32_C(0x00005C00)
#define WD_BASE UINT32_C(0x00007000)
#define GPIOCTRL_BASE UINT32_C(0x00007C00)
#define GPIODATA_BASE UINT32_C(0x00007F00)
#define CANA_BASE UINT32_C(0x00048000)
#define CLKCFG_BASE UINT32_C(0x0005D200)
#define CPUSYS_BASE UINT32_C(0x0005D300)
#define FLASH0CTRL_BASE UINT32_C(0x0005F800)

/* ---- CPU Timer 0 (SPRUHM8 CPUTIMER_REGS; hw_cputimer.h) ---- */
#define CPUTIMER_TIM_OFS 0x0000u  /* 32-bit counter */
#define CPUTIMER_PRD_OFS 0x0002u  /* 32-bit period */
#define CPUTIMER_TCR_OFS 0x0004u  /* control */
#define CPUTIMER_TPR_OFS 0x0006u  /* prescale low */
#define CPUTIMER_TPRH_OFS 0x0007u /* prescale high */
#define CPUTIMER_TCR_TSS 0x0010u  /* stop */
#define CPUTIMER_TCR_TRB 0x0020u  /* reload */
#define CPUTIMER_TCR_FREE 0x0800u
#define CPUTIMER_TCR_TIE 0x4000u  /* interrupt enable */
#define CPUTIMER_TCR_TIF 0x8000u  /* interrupt flag, write 1 to clear */

/* ---- PIE (SPRUHM8 PIE_CTRL_REGS; hw_pie.h). TINT0 is PIE group 1, INTx7. ---- */
#define PIE_PIECTRL_OFS 0x0000u
#define PIE_PIEACK_OFS 0x0001u
#define PIE_PIEIER1_OFS 0x0002u
#define PIE_PIEIFR1_OFS 0x0003u
#define PIE_PIECTRL_ENPIE 0x0001u
#define PIE_GROUP1 0x0001u        /* PIEACK.ACK1, CPU IER.INT1 */
#define PIE_INTX7 0x0040u         /* PIEIER1.INTx7 = TINT0 */
/* PIE vector table: 32 CPU vectors of 2 words, then INT1.1; INT1.7 (TIMER0) at word 0x4C. */
#define PIEVECT_TIMER0_OFS 0x004Cu

/* ---- Watchdog (SPRUHM8 WD_REGS; hw_sysctl.h) ---- */
#define WD_SCSR_OFS 0x0022u
#define WD_WDCNTR_OFS 0x0023u
#define WD_WDKEY_OFS 0x0025u
#define WD_WDCR_OFS 0x0029u
#define WD_WDWCR_OFS 0x002Au
#define WD_WDCR_WDCHK 0x0028u     /* WDCHK = 101b, must be written with every WDCR write */
#define WD_WDCR_WDDIS 0x0040u
#define WD_WDCR_WDPS_64 0x0007u   /* WDCLK / 64 */

/* ---- Clock (SPRUHM8 CLK_CFG_REGS; hw_sysctl.h) ---- */
#define CLKCFG_CLKSRCCTL1_OFS 0x0008u
#define CLKCFG_CLKSRCCTL2_OFS 0x000Au
#define CLKCFG_SYSPLLCTL1_OFS 0x000Eu
#define CLKCFG_SYSPLLMULT_OFS 0x0014u
#define CLKCFG_SYSPLLSTS_OFS 0x0016u
#define CLKCFG_SYSCLKDIVSEL_OFS 0x0022u
#define CLKCFG_SYSPLLCTL1_PLLEN 0x0001u
#define CLKCFG_SYSPLLCTL1_PLLCLKEN 0x0002u
#define CLKCFG_SYSPLLSTS_LOCKS 0x0001u
#define CLKCFG_CLKSRCCTL2_CANABCLKSEL_MASK UINT32_C(0x0000000C) /* 3:2, 00 = PERx.SYSCLK */

/* ---- Peripheral clock gates (SPRUHM8 CPU_SYS_REGS; hw_sysctl.h) ---- */
#define CPUSYS_PCLKCR0_OFS 0x0022u  /* bit 3: CPUTIMER0 */
#define CPUSYS_PCLKCR4_OFS 0x002Au  /* bit 0: EQEP1 */
#define CPUSYS_PCLKCR10_OFS 0x0036u /* bit 0: CAN_A */
#define CPUSYS_PCLKCR16_OFS 0x0042u /* bit 16: DAC_A */

/* ---- Flash read control (SPRUHM8 FLASH_CTRL_REGS; hw_flash.h) ---- */
#define FLASH_FRDCNTL_OFS 0x0000u       /* RWAIT in bits 11:8 */
#define FLASH_FBFALLBACK_OFS 0x0020u    /* BNKPWR0 bits 1:0, 3 = active */
#define FLASH_FPAC1_OFS 0x0024u         /* PMPPWR bit 0, 1 = active */
#define FLASH_FRD_INTF_CTRL_OFS 0x0180u /* bit 0 prefetch, bit 1 data cache */

/* ---- GPIO (SPRUHM8 GPIO_CTRL_REGS and GPIO_DATA_REGS; hw_gpio.h) ---- */
#define GPIO_GPACTRL_OFS 0x0000u
#define GPIO_GPAQSEL1_OFS 0x0002u
#define GPIO_GPAQSEL2_OFS 0x0004u
#define GPIO_GPAMUX1_OFS 0x0006u
#define GPIO_GPAMUX2_OFS 0x0008u
#define GPIO_GPADIR_OFS 0x000Au
#define GPIO_GPAPUD_OFS 0x000Cu
#define GPIO_GPAGMUX1_OFS 0x0020u
#define GPIO_GPAGMUX2_OFS 0x0022u
#define GPIO_GPDMUX1_OFS 0x00C6u
#define GPIO_GPDGMUX1_OFS 0x00E0u
#define GPIO_GPADAT_OFS 0x0000u   /* GPIO_DATA_REGS */
#define GPIO_GPASET_OFS 0x0002u
#define GPIO_GPACLEAR_OFS 0x0004u
#define GPIO_BANK_STRIDE 0x0040u  /* GPIO_CTRL_REGS: bank B, C, D... follow every 0x40 words */

/* ---- eQEP1 (SPRUHM8 EQEP_REGS; hw_eqep.h) ---- */
#define EQEP_QPOSCNT_OFS 0x0000u  /* 32-bit */
#define EQEP_QPOSINIT_OFS 0x0002u /* 32-bit */
#define EQEP_QPOSMAX_OFS 0x0004u  /* 32-bit */
#define EQEP_QPOSILAT_OFS 0x0008u /* 32-bit */
#define EQEP_QDECCTL_OFS 0x0014u
#define EQEP_QEPCTL_OFS 0x0015u
#define EQEP_QEINT_OFS 0x0018u
#define EQEP_QFLG_OFS 0x0019u
#define EQEP_QCLR_OFS 0x001Au
#define EQEP_QEPSTS_OFS 0x001Cu
#define EQEP_QEPCTL_QPEN 0x0008u      /* position counter enable */
#define EQEP_QEPCTL_PCRM_MAX 0x1000u  /* PCRM = 01: reset on QPOSMAX (free-running 32 bits) */
#define EQEP_QEPCTL_IEL_RISE 0x0010u  /* IEL = 01: latch QPOSILAT on index rising edge */
#define EQEP_QEPCTL_FREE_SOFT 0x8000u /* FREE_SOFT = 10: keep counting under the debugger */
#define EQEP_QFLG_PCE 0x0002u         /* position counter error */
#define EQEP_QFLG_PHE 0x0004u         /* quadrature phase error */
#define EQEP_QFLG_IEL 0x0400u         /* index event latched */
#define EQEP_QEPSTS_PCEF 0x0001u      /* position counter error (status) */

/* ---- Buffered DAC A (SPRUHM8 DAC_REGS; hw_dac.h) ---- */
#define DAC_DACCTL_OFS 0x0001u
#define DAC_DACVALA_OFS 0x0002u
#define DAC_DACVALS_OFS 0x0003u
#define DAC_DACOUTEN_OFS 0x0004u
#define DAC_DACCTL_DACREFSEL 0x0001u  /* 1: VREFHI (3.0 V on the LaunchPad) */

/* ---- DCAN A (SPRUHM8 CAN_REGS, "Offset (x16)"; hw_can.h). 32-bit registers. ---- */
#define CAN_CTL_OFS 0x0000u
#define CAN_ES_OFS 0x0004u
#define CAN_ERRC_OFS 0x0008u
#define CAN_BTR_OFS 0x000Cu
#define CAN_RAM_INIT_OFS 0x0040u
#define CAN_ABOTR_OFS 0x0080u
#define CAN_TXRQ_21_OFS 0x0088u
#define CAN_NDAT_21_OFS 0x009Cu
#define CAN_IF1CMD_OFS 0x0100u
#define CAN_IF1MSK_OFS 0x0104u
#define CAN_IF1ARB_OFS 0x0108u
#define CAN_IF1MCTL_OFS 0x010Cu
#define CAN_IF1DATA_OFS 0x0110u
#define CAN_IF1DATB_OFS 0x0114u
#define CAN_IF2CMD_OFS 0x0120u
#define CAN_IF2MSK_OFS 0x0124u
#define CAN_IF2ARB_OFS 0x0128u
#define CAN_IF2MCTL_OFS 0x012Cu
#define CAN_IF2DATA_OFS 0x0130u
#define CAN_IF2DATB_OFS 0x0134u
#define CAN_CTL_INIT UINT32_C(0x00000001)
#define CAN_CTL_CCE UINT32_C(0x00000040)
#define CAN_CTL_ABO UINT32_C(0x00000200)
#define CAN_CTL_PMD_OFF UINT32_C(0x00001400)  /* PMD = 0101b: parity off */
#define CAN_CTL_SWR UINT32_C(0x00008000)
#define CAN_ES_BOFF UINT32_C(0x00000080)
#define CAN_RAM_INIT_KEY UINT32_C(0x0000000A) /* KEY3..0 = 1010b */
#define CAN_RAM_INIT_START UINT32_C(0x00000010)
#define CAN_RAM_INIT_DONE UINT32_C(0x00000020)
#define CAN_IFCMD_BUSY UINT32_C(0x00008000)
#define CAN_IFCMD_DATA_B UINT32_C(0x00010000)
#define CAN_IFCMD_DATA_A UINT32_C(0x00020000)
#define CAN_IFCMD_TXRQST UINT32_C(0x00040000)  /* on read: clear NewDat */
#define CAN_IFCMD_CLRINTPND UINT32_C(0x00080000)
#define CAN_IFCMD_CONTROL UINT32_C(0x00100000)
#define CAN_IFCMD_ARB UINT32_C(0x00200000)
#define CAN_IFCMD_MASK UINT32_C(0x00400000)
#define CAN_IFCMD_DIR UINT32_C(0x00800000)     /* 1: interface -> message object */
#define CAN_IFMSK_MDIR UINT32_C(0x40000000)
#define CAN_IFMSK_MXTD UINT32_C(0x80000000)
#define CAN_IFARB_DIR UINT32_C(0x20000000)     /* 1: transmit object */
#define CAN_IFARB_MSGVAL UINT32_C(0x80000000)
#define CAN_IFARB_STD_SHIFT 18u        /* 11-bit identifier in ID[28:18] */
#define CAN_IFMCTL_DLC_MASK 0x000Fu
#define CAN_IFMCTL_EOB 0x0080u
#define CAN_IFMCTL_TXRQST 0x0100u
#define CAN_IFMCTL_UMASK 0x1000u
#define CAN_IFMCTL_NEWDAT 0x8000u

#endif /* BOARD_F28379D_REGS_H */
