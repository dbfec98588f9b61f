/* SPDX-License-Identifier: MIT */
/**
 * @file servo_config.h
 * @brief Compile-time capacities of the portable core. A board may override them with -D.
 *
 * Every buffer of the core is sized from these at compile time; run-time values (the period N,
 * the state count n) are checked against them when a configuration is accepted.
 */
#ifndef SERVO_CONFIG_H
#define SERVO_CONFIG_H

#ifdef __cplusplus
extern "C" {
#endif

/** Largest repetitive period N in samples (10 kHz loop, 1 Hz period). */
#ifndef SERVO_N_MAX
#define SERVO_N_MAX 10000
#endif

/** Largest state dimension n of the general SMRC law (4). */
#ifndef SMRC_NX_MAX
#define SMRC_NX_MAX 6
#endif

/* Keeps a function out of line under whole-program optimisation (-flto: the Cortex-M4F images,
 * boards/toolchain/arm_gcc.cmake): the control interrupt's entry (servo_isr, the root the
 * instruction counts and the call-graph checks start from), every function that makes an
 * indirect call (the checks resolve such a call by the name of the function it is in), and a
 * rare path of the interrupt whose registers would otherwise be saved on every tick
 * (smrc_pp_record_read, servo_isr_record_take). GCC and Clang only; other compilers (C28x)
 * inline across files only when told to, and get nothing. */
#if defined(__GNUC__) || defined(__clang__)
#define SERVO_NOINLINE __attribute__((noinline))
#else
#define SERVO_NOINLINE
#endif

/* Inlines a small function into each caller where the compiler's size rule would keep one copy
 * out of line for several callers (the heartbeat flags: the interrupt's record of a kept tick and
 * the background's status). GCC and Clang only; elsewhere the compiler decides. */
#if defined(__GNUC__) || defined(__clang__)
#define SERVO_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define SERVO_ALWAYS_INLINE inline
#endif

/* C99-compatible compile-time assertion (C28x compilers in C99 mode lack _Static_assert). */
#define SERVO_STATIC_ASSERT(cond, name) typedef char servo_static_assert_##name[(cond) ? 1 : -1]

SERVO_STATIC_ASSERT(SERVO_N_MAX >= 1 && SERVO_N_MAX <= 1000000L, servo_n_max_in_range);
SERVO_STATIC_ASSERT(SMRC_NX_MAX >= 1 && SMRC_NX_MAX <= 16, smrc_nx_max_in_range);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_CONFIG_H */
