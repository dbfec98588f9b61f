/* SPDX-License-Identifier: MIT */
/**
 * @file board.h
 * @brief What the STM32G474 Nucleo board files share with each other and with main(): clock
 *        constants, pin assignment, per-peripheral init, the watchdog service.
 *        Not part of the HAL: nothing in firmware/ sees this header.
 */
#ifndef BOARD_G474_BOARD_H
#define BOARD_G474_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#define G4_SYSCLK_HZ INT32_C(170000000)  /* HSI16 / 4 x 85 / 2 */
#define G4_PLLM 4u                       /* 16 MHz / 4 = 4 MHz PLL input (2.66..8 MHz, RM0440 7.2.4) */
#define G4_PLLN 85u                      /* VCO 340 MHz (96..344 MHz) */
#define G4_FLASH_LATENCY_170MHZ 4u       /* RM0440 table 9: 4 WS for HCLK <= 170 MHz, range 1 boost */
#define G4_NOMINAL_RATE_HZ 100           /* the paper's Ts = 10 ms; ctrl_rate_hz selects 1..40000 Hz */
/* The recorder's capture buffer in 32-bit words (issue 18: at least 16 kB here). CMakeLists.txt
 * reads this line and builds servo_app with SERVO_RECORDER_WORDS = it (servo/app/recorder.h).
 * 16 kB is what fits: the image takes 103 788 of 131 072 bytes of RAM without it (servo_g474.report),
 * so recorder.h's default of 32 kB would not fit; with it about 120.3 kB. */
#define G4_RECORDER_WORDS 4096
#if (G4_RECORDER_WORDS * 4) < 16384
#error "the STM32G474's recorder buffer must hold at least 16 kB (issue 18)"
#endif
#if defined(SERVO_RECORDER_WORDS) && (SERVO_RECORDER_WORDS != G4_RECORDER_WORDS)
#error "SERVO_RECORDER_WORDS differs from G4_RECORDER_WORDS"
#endif
/* FDCAN1's kernel clock: PCLK1 = SYSCLK (RCC_CCIPR.FDCANSEL = 10, APB1 /1, CKDIV /1). The bit
 * rate is the bus's, BOARD_CAN_BITRATE_BPS (boards/common/include/board_common/can_bit_timing.h). */
#define G4_CAN_CLOCK_HZ G4_SYSCLK_HZ

/* Pins (NUCLEO-G474RE; check against its user manual UM2505 before wiring). */
#define G4_PIN_ENC_A 0u                  /* PA0, AF1: TIM2_CH1 (Arduino A0) */
#define G4_PIN_ENC_B 1u                  /* PA1, AF1: TIM2_CH2 (Arduino A1) */
#define G4_PIN_DAC 4u                    /* PA4, analog: DAC1_OUT1 (Arduino A2) */
#define G4_PIN_CAN_RX 11u                /* PA11, AF9: FDCAN1_RX (morpho CN10) */
#define G4_PIN_CAN_TX 12u                /* PA12, AF9: FDCAN1_TX (morpho CN10) */
#define G4_PIN_ENABLE 10u                /* PB10, output, high = amplifier enabled (Arduino D6) */
#define G4_PIN_FAULT 4u                  /* PB4, input with pull-up, low = fault (Arduino D5) */

/* Per-peripheral set-up, called in this order by hal_board_init. */
void board_gpio_init(void);
void board_encoder_init(void);
void board_drive_init(void);
void board_can_init(void);
void board_nvm_init(void);
void board_timer_init(void);

/* Pin helpers: mode 0 in, 1 out, 2 alternate function af, 3 analog. */
void board_gpio_config(uint32_t port_base, uint32_t pin, uint32_t mode, uint32_t af);
void board_gpio_write(uint32_t port_base, uint32_t pin, bool high);
bool board_gpio_read(uint32_t port_base, uint32_t pin);

/* The control interrupt (TIM6 update, vector TIM6_DAC): clears UIF, calls servo_isr, notes an
 * overrun. Placed in the vector table by startup.c. */
void TIM6_DAC_IRQHandler(void);
uint32_t board_timer_ticks(void);
bool board_timer_running(void);

/* Background: reload the IWDG when the control interrupt has run since the last service (or the
 * timer is stopped on purpose); main() calls it after every servo_poll, the flash routines call
 * board_watchdog_kick between page operations. */
void board_watchdog_service(void);
void board_watchdog_kick(void);

#endif /* BOARD_G474_BOARD_H */
