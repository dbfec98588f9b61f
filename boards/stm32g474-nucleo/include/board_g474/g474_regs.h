/* SPDX-License-Identifier: MIT */
/**
 * @file g474_regs.h
 * @brief The STM32G474 registers this port uses: base address + byte offset, bit fields, named
 *        as ST's reference manual RM0440 (rev 8) names them. Written for the port, not ST's
 *        CMSIS device header; the offsets were cross-checked against STMicroelectronics/
 *        cmsis_device_g4 v1.2.4 (Include/stm32g474xx.h). Section numbers are RM0440's.
 */
#ifndef BOARD_G474_G474_REGS_H
#define BOARD_G474_G474_REGS_H

#include <stdint.h>

/* One 32-bit peripheral register at an absolute address. With G4_HOST_REGS (the port's host
 * test, boards/stm32g474-nucleo/host_test) every access lands in arrays of words instead and the
 * CPU instructions (cpsid, dmb, ...) become nothing. */
#if defined(G4_HOST_REGS)
volatile uint32_t *g4_host_reg(uint32_t addr);
#define G4_REG(addr) (*g4_host_reg((uint32_t)(addr)))
#define G4_ASM(text) ((void)0)
#else
#define G4_REG(addr) (*(volatile uint32_t *)(uintptr_t)(addr))
#define G4_ASM(text) __asm__ volatile(text ::: "memory")
#endif

/* ---- Memory map (RM0440 2.2, table 4) ---- */
#define FLASH_MEM_BASE UINT32_C(0x08000000)  /* main flash, 512 kB on the STM32G474RE */
#define SRAM1_BASE UINT32_C(0x20000000)      /* 80 kB */
#define SRAM2_BASE UINT32_C(0x20014000)      /* 16 kB */
#define CCMSRAM_BASE UINT32_C(0x10000000)    /* 32 kB, aliased at 0x20018000 */

/* ---- RCC (RM0440 7.4) ---- */
#define RCC_BASE UINT32_C(0x40021000)
#define RCC_CR_OFS 0x00u
#define RCC_CR_HSION (UINT32_C(1) << 8)
#define RCC_CR_HSIRDY (UINT32_C(1) << 10)
#define RCC_CR_PLLON (UINT32_C(1) << 24)
#define RCC_CR_PLLRDY (UINT32_C(1) << 25)
#define RCC_CFGR_OFS 0x08u
#define RCC_CFGR_SW_MASK UINT32_C(0x3)       /* SW[1:0] */
#define RCC_CFGR_SW_PLL UINT32_C(0x3)        /* 11: PLLRCLK */
#define RCC_CFGR_SWS_SHIFT 2u                /* SWS[3:2] */
#define RCC_CFGR_HPRE_SHIFT 4u               /* HPRE[7:4]: 0xxx = /1, 1000 = /2 */
#define RCC_CFGR_HPRE_MASK (UINT32_C(0xF) << 4)
#define RCC_CFGR_HPRE_DIV2 (UINT32_C(0x8) << 4)
#define RCC_CFGR_PPRE1_SHIFT 8u              /* PPRE1[10:8]: 0xx = /1 */
#define RCC_CFGR_PPRE2_SHIFT 11u             /* PPRE2[13:11]: 0xx = /1 */
#define RCC_PLLCFGR_OFS 0x0Cu
#define RCC_PLLCFGR_PLLSRC_HSI16 UINT32_C(0x2) /* PLLSRC[1:0] = 10 */
#define RCC_PLLCFGR_PLLM_SHIFT 4u            /* PLLM[7:4]: /(PLLM + 1) */
#define RCC_PLLCFGR_PLLN_SHIFT 8u            /* PLLN[14:8]: x PLLN, 8..127 */
#define RCC_PLLCFGR_PLLREN (UINT32_C(1) << 24)
#define RCC_PLLCFGR_PLLR_SHIFT 25u           /* PLLR[26:25]: 00 = /2 */
#define RCC_AHB2ENR_OFS 0x4Cu
#define RCC_AHB2ENR_GPIOAEN (UINT32_C(1) << 0)
#define RCC_AHB2ENR_GPIOBEN (UINT32_C(1) << 1)
#define RCC_AHB2ENR_DAC1EN (UINT32_C(1) << 16)
#define RCC_APB1ENR1_OFS 0x58u
#define RCC_APB1ENR1_TIM2EN (UINT32_C(1) << 0)
#define RCC_APB1ENR1_TIM5EN (UINT32_C(1) << 3)
#define RCC_APB1ENR1_TIM6EN (UINT32_C(1) << 4)
#define RCC_APB1ENR1_FDCANEN (UINT32_C(1) << 25)
#define RCC_APB1ENR1_PWREN (UINT32_C(1) << 28)
#define RCC_CCIPR_OFS 0x88u
#define RCC_CCIPR_FDCANSEL_SHIFT 24u         /* FDCANSEL[25:24]: 10 = PCLK1 */
#define RCC_CCIPR_FDCANSEL_MASK (UINT32_C(0x3) << 24)
#define RCC_CCIPR_FDCANSEL_PCLK1 (UINT32_C(0x2) << 24)

/* ---- PWR (RM0440 6.4): range 1 boost mode for HCLK > 150 MHz ---- */
#define PWR_BASE UINT32_C(0x40007000)
#define PWR_CR1_OFS 0x00u
#define PWR_CR1_VOS_MASK (UINT32_C(0x3) << 9) /* VOS[10:9]: 01 = range 1 */
#define PWR_CR1_VOS_RANGE1 (UINT32_C(0x1) << 9)
#define PWR_SR2_OFS 0x14u
#define PWR_SR2_VOSF (UINT32_C(1) << 10)
#define PWR_CR5_OFS 0x80u
#define PWR_CR5_R1MODE (UINT32_C(1) << 8)    /* 0 = range 1 boost mode, 1 = range 1 normal */

/* ---- FLASH (RM0440 3.7) ---- */
#define FLASH_R_BASE UINT32_C(0x40022000)
#define FLASH_ACR_OFS 0x00u
#define FLASH_ACR_LATENCY_MASK UINT32_C(0xF) /* LATENCY[3:0]: wait states */
#define FLASH_ACR_PRFTEN (UINT32_C(1) << 8)
#define FLASH_ACR_ICEN (UINT32_C(1) << 9)
#define FLASH_ACR_DCEN (UINT32_C(1) << 10)
#define FLASH_ACR_ICRST (UINT32_C(1) << 11)  /* written only while ICEN = 0 */
#define FLASH_ACR_DCRST (UINT32_C(1) << 12)  /* written only while DCEN = 0 */
#define FLASH_KEYR_OFS 0x08u
#define FLASH_KEY1 UINT32_C(0x45670123)
#define FLASH_KEY2 UINT32_C(0xCDEF89AB)
#define FLASH_SR_OFS 0x10u
#define FLASH_SR_EOP (UINT32_C(1) << 0)
#define FLASH_SR_OPERR (UINT32_C(1) << 1)
#define FLASH_SR_PROGERR (UINT32_C(1) << 3)
#define FLASH_SR_WRPERR (UINT32_C(1) << 4)
#define FLASH_SR_PGAERR (UINT32_C(1) << 5)
#define FLASH_SR_SIZERR (UINT32_C(1) << 6)
#define FLASH_SR_PGSERR (UINT32_C(1) << 7)
#define FLASH_SR_MISERR (UINT32_C(1) << 8)
#define FLASH_SR_FASTERR (UINT32_C(1) << 9)
#define FLASH_SR_RDERR (UINT32_C(1) << 14)
#define FLASH_SR_OPTVERR (UINT32_C(1) << 15)
#define FLASH_SR_BSY (UINT32_C(1) << 16)
#define FLASH_SR_ERRORS (FLASH_SR_OPERR | FLASH_SR_PROGERR | FLASH_SR_WRPERR | FLASH_SR_PGAERR | \
                         FLASH_SR_SIZERR | FLASH_SR_PGSERR | FLASH_SR_MISERR | FLASH_SR_FASTERR | \
                         FLASH_SR_RDERR | FLASH_SR_OPTVERR)
#define FLASH_CR_OFS 0x14u
#define FLASH_CR_PG (UINT32_C(1) << 0)
#define FLASH_CR_PER (UINT32_C(1) << 1)
#define FLASH_CR_PNB_SHIFT 3u                /* PNB[9:3]: page number within the bank */
#define FLASH_CR_BKER (UINT32_C(1) << 11)    /* 1 = bank 2 (dual-bank mode, DBANK = 1) */
#define FLASH_CR_STRT (UINT32_C(1) << 16)
#define FLASH_CR_LOCK (UINT32_C(1) << 31)
#define FLASH_OPTR_OFS 0x20u
#define FLASH_OPTR_DBANK (UINT32_C(1) << 22) /* 1 = dual bank, 2 kB pages (factory setting) */

/* ---- GPIO (RM0440 9.4), port x at GPIOA_BASE + 0x400 x ---- */
#define GPIOA_BASE UINT32_C(0x48000000)
#define GPIOB_BASE UINT32_C(0x48000400)
#define GPIO_MODER_OFS 0x00u                 /* 2 bits per pin: 00 in, 01 out, 10 AF, 11 analog */
#define GPIO_OTYPER_OFS 0x04u
#define GPIO_OSPEEDR_OFS 0x08u
#define GPIO_PUPDR_OFS 0x0Cu                 /* 2 bits per pin: 01 pull-up */
#define GPIO_IDR_OFS 0x10u
#define GPIO_ODR_OFS 0x14u
#define GPIO_BSRR_OFS 0x18u                  /* BS[15:0] set, BR[31:16] reset */
#define GPIO_AFRL_OFS 0x20u                  /* 4 bits per pin 0..7 */
#define GPIO_AFRH_OFS 0x24u                  /* 4 bits per pin 8..15 */

/* ---- General-purpose timers TIM2/TIM5 (RM0440 29.5), basic timer TIM6 (RM0440 31.4) ---- */
#define TIM2_BASE UINT32_C(0x40000000)       /* 32-bit counter */
#define TIM5_BASE UINT32_C(0x40000C00)       /* 32-bit counter */
#define TIM6_BASE UINT32_C(0x40001000)       /* 16-bit basic timer */
#define TIM_CR1_OFS 0x00u
#define TIM_CR1_CEN (UINT32_C(1) << 0)
#define TIM_CR1_URS (UINT32_C(1) << 2)       /* update interrupt only on overflow (not UG) */
#define TIM_CR1_ARPE (UINT32_C(1) << 7)
#define TIM_SMCR_OFS 0x08u
#define TIM_SMCR_SMS_ENC3 UINT32_C(0x3)      /* SMS[3:0] = 0011: encoder mode 3 (x4) */
#define TIM_DIER_OFS 0x0Cu
#define TIM_DIER_UIE (UINT32_C(1) << 0)
#define TIM_SR_OFS 0x10u
#define TIM_SR_UIF (UINT32_C(1) << 0)
#define TIM_SR_TERRF (UINT32_C(1) << 23)     /* encoder transition error */
#define TIM_EGR_OFS 0x14u
#define TIM_EGR_UG (UINT32_C(1) << 0)
#define TIM_CCMR1_OFS 0x18u
#define TIM_CCMR1_CC1S_TI1 (UINT32_C(0x1) << 0) /* CC1S[1:0] = 01: IC1 on TI1 */
#define TIM_CCMR1_IC1F_SHIFT 4u              /* IC1F[7:4] */
#define TIM_CCMR1_CC2S_TI2 (UINT32_C(0x1) << 8) /* CC2S[9:8] = 01: IC2 on TI2 */
#define TIM_CCMR1_IC2F_SHIFT 12u             /* IC2F[15:12] */
#define TIM_CCER_OFS 0x20u
#define TIM_CNT_OFS 0x24u
#define TIM_PSC_OFS 0x28u
#define TIM_ARR_OFS 0x2Cu

/* ---- DAC1 (RM0440 22.7) ---- */
#define DAC1_BASE UINT32_C(0x50000800)
#define DAC_CR_OFS 0x00u
#define DAC_CR_EN1 (UINT32_C(1) << 0)
#define DAC_DHR12R1_OFS 0x08u
#define DAC_DOR1_OFS 0x2Cu
#define DAC_MCR_OFS 0x3Cu
#define DAC_MCR_MODE1_NORMAL_BUF UINT32_C(0x0) /* MODE1[2:0] = 000: buffer on, external pin */
#define DAC_MCR_HFSEL_160MHZ (UINT32_C(0x2) << 14) /* HFSEL[15:14] = 10: AHB above 160 MHz */

/* ---- IWDG (RM0440 42.4) ---- */
#define IWDG_BASE UINT32_C(0x40003000)
#define IWDG_KR_OFS 0x00u
#define IWDG_KEY_RELOAD UINT32_C(0xAAAA)
#define IWDG_KEY_ENABLE UINT32_C(0x5555)     /* write access to PR, RLR, WINR */
#define IWDG_KEY_START UINT32_C(0xCCCC)
#define IWDG_PR_OFS 0x04u                    /* PR[2:0]: /4 << PR */
#define IWDG_RLR_OFS 0x08u                   /* RL[11:0] */
#define IWDG_SR_OFS 0x0Cu                    /* PVU, RVU, WVU: update in progress */

/* ---- FDCAN1 (RM0440 44.4) and its message RAM (44.3.3) ---- */
#define FDCAN1_BASE UINT32_C(0x40006400)
#define FDCAN_CCCR_OFS 0x018u
#define FDCAN_CCCR_INIT (UINT32_C(1) << 0)
#define FDCAN_CCCR_CCE (UINT32_C(1) << 1)
#define FDCAN_CCCR_DAR (UINT32_C(1) << 6)
#define FDCAN_CCCR_FDOE (UINT32_C(1) << 8)
#define FDCAN_CCCR_BRSE (UINT32_C(1) << 9)
#define FDCAN_NBTP_OFS 0x01Cu                /* NSJW[31:25] NBRP[24:16] NTSEG1[15:8] NTSEG2[6:0] */
#define FDCAN_PSR_OFS 0x044u
#define FDCAN_PSR_BO (UINT32_C(1) << 7)
#define FDCAN_IR_OFS 0x050u
#define FDCAN_IE_OFS 0x054u
#define FDCAN_RXGFC_OFS 0x080u
#define FDCAN_RXGFC_RRFE (UINT32_C(1) << 0)  /* reject remote frames, extended */
#define FDCAN_RXGFC_RRFS (UINT32_C(1) << 1)  /* reject remote frames, standard */
#define FDCAN_RXGFC_ANFE_REJECT (UINT32_C(0x2) << 2) /* ANFE[3:2] = 10: reject non-matching ext. */
#define FDCAN_RXGFC_ANFS_REJECT (UINT32_C(0x2) << 4) /* ANFS[5:4] = 10: reject non-matching std. */
#define FDCAN_RXGFC_LSS_SHIFT 16u            /* LSS[20:16]: standard filter elements in use */
#define FDCAN_RXF0S_OFS 0x090u
#define FDCAN_RXF0S_F0FL_MASK UINT32_C(0xF)  /* F0FL[3:0]: fill level */
#define FDCAN_RXF0S_F0GI_SHIFT 8u            /* F0GI[9:8]: get index */
#define FDCAN_RXF0A_OFS 0x094u
#define FDCAN_TXBC_OFS 0x0C0u
#define FDCAN_TXBC_TFQM (UINT32_C(1) << 24)  /* 0 = Tx FIFO (order kept), 1 = queue */
#define FDCAN_TXFQS_OFS 0x0C4u
#define FDCAN_TXFQS_TFQPI_SHIFT 16u          /* TFQPI[17:16]: put index */
#define FDCAN_TXFQS_TFQF (UINT32_C(1) << 21) /* Tx FIFO full */
#define FDCAN_TXBAR_OFS 0x0CCu
#define FDCAN_CKDIV_OFS 0x100u

/* Message RAM of FDCAN1: 212 words, fixed layout (RM0440 44.3.3, figure 403). */
#define SRAMCAN_BASE UINT32_C(0x4000A400)
#define SRAMCAN_FLSSA_OFS 0x0000u            /* 28 standard ID filter elements, 1 word each */
#define SRAMCAN_FLESA_OFS 0x0070u            /* 8 extended ID filter elements, 2 words each */
#define SRAMCAN_RF0SA_OFS 0x00B0u            /* Rx FIFO 0: 3 elements of 18 words */
#define SRAMCAN_RF1SA_OFS 0x0188u            /* Rx FIFO 1: 3 elements of 18 words */
#define SRAMCAN_TEFSA_OFS 0x0260u            /* Tx event FIFO: 3 elements of 2 words */
#define SRAMCAN_TBSA_OFS 0x0278u             /* Tx buffers: 3 elements of 18 words */
#define SRAMCAN_SIZE 0x0350u
#define SRAMCAN_ELEMENT_BYTES 72u            /* 18 words: header (2) + 64 data bytes */
#define SRAMCAN_FIFO_ELEMENTS 3u
/* Standard filter element S0 (RM0440 44.3.12, table 402) */
#define SFE_SFT_CLASSIC (UINT32_C(0x2) << 30) /* SFT = 10: classic filter SFID1 & mask SFID2 */
#define SFE_SFEC_FIFO0 (UINT32_C(0x1) << 27)  /* SFEC = 001: store in Rx FIFO 0 */
#define SFE_SFID1_SHIFT 16u
/* Rx/Tx element header (tables 397, 399) */
#define CANE_XTD (UINT32_C(1) << 30)
#define CANE_RTR (UINT32_C(1) << 29)
#define CANE_STDID_SHIFT 18u                 /* standard ID in ID[28:18] */
#define CANE_DLC_SHIFT 16u                   /* DLC[19:16] in the second word */
#define CANE_FDF (UINT32_C(1) << 21)

/* ---- Cortex-M4 system (ARMv7-M ARM, B3; PM0214) ---- */
#define SCB_VTOR UINT32_C(0xE000ED08)
#define SCB_CPACR UINT32_C(0xE000ED88)       /* CP10, CP11 full access: bits 23:20 */
#define NVIC_ISER0 UINT32_C(0xE000E100)      /* set-enable, 32 IRQs per word */
#define NVIC_ICER0 UINT32_C(0xE000E180)      /* clear-enable */
#define NVIC_ICPR0 UINT32_C(0xE000E280)      /* clear-pending */
#define NVIC_IPR0 UINT32_C(0xE000E400)       /* priority, 8 bits per IRQ (4 implemented, MSBs) */
#define IRQ_TIM6_DAC 54u                     /* RM0440 table 97: TIM6_DAC_IRQn, vector 0x118 */
#define IRQ_COUNT 102u                       /* external interrupts of the STM32G474 */

#endif /* BOARD_G474_G474_REGS_H */
