/* SPDX-License-Identifier: MIT */
/**
 * @file ti_shim.h
 * @brief TI C28x keywords and intrinsics used by this board, with stand-ins for gcc/clang.
 *
 * With TI's cl2000 (__TI_COMPILER_VERSION__ defined) the macros expand to the real keyword or
 * intrinsic. With any other compiler they expand to something of the same type and shape, so
 * the port can be compiled with strict warnings (cross.c2000_port_compile) without TI's tools.
 * The stand-ins never run: they exist so that a compiler checks everything else.
 *
 *   F28_INTERRUPT    __interrupt: the function is an interrupt service routine
 *   F28_RAMFUNC      __attribute__((ramfunc)): placed in .TI.ramfunc (run from RAM)
 *   F28_EALLOW/EDIS  open / close write access to protected registers
 *   F28_IER / F28_IFR the CPU's interrupt enable / flag registers (__cregister)
 *   F28_DINT_SAVE()  __disable_interrupts(): disable INTM, return the previous ST1
 *   F28_INT_RESTORE(s) __restore_interrupt(s)
 *   F28_EINT         clear INTM (enable interrupts globally)
 *   F28_BARRIER()    compiler barrier (C28x has no store reordering to fence)
 *   F28_BYTE(p, i)   __byte(p, i): the i-th 8-bit octet of a 16-bit-char array (not used by
 *                    the HAL, which keeps one octet per uint16_t; here for completeness)
 */
#ifndef BOARD_F28379D_TI_SHIM_H
#define BOARD_F28379D_TI_SHIM_H

#include <stdint.h>

#if defined(__TI_COMPILER_VERSION__)

extern __cregister volatile unsigned int IER;
extern __cregister volatile unsigned int IFR;
#define F28_INTERRUPT __interrupt
#define F28_RAMFUNC __attribute__((ramfunc))
#define F28_EALLOW __asm(" EALLOW")
#define F28_EDIS __asm(" EDIS")
#define F28_EINT __asm(" CLRC INTM")
#define F28_IER IER
#define F28_IFR IFR
#define F28_DINT_SAVE() ((uint16_t)__disable_interrupts())
#define F28_INT_RESTORE(s) ((void)__restore_interrupt((unsigned int)(s)))
#define F28_BARRIER() __asm(" NOP")
#define F28_BYTE(p, i) __byte((int *)(p), (unsigned int)(i))

#else /* gcc / clang: compile-only stand-ins */

extern volatile uint16_t f28_shim_ier; /* never linked: compile checks only */
extern volatile uint16_t f28_shim_ifr;
#define F28_INTERRUPT
#define F28_RAMFUNC
#define F28_EALLOW ((void)0)
#define F28_EDIS ((void)0)
#define F28_EINT ((void)0)
#define F28_IER f28_shim_ier
#define F28_IFR f28_shim_ifr
#define F28_DINT_SAVE() ((uint16_t)0u)
#define F28_INT_RESTORE(s) ((void)(s))
#define F28_BARRIER() __asm__ __volatile__("" ::: "memory")
#define F28_BYTE(p, i) (((const uint16_t *)(p))[(i) >> 1] >> (8u * ((i) & 1u)) & 0xFFu)

#endif

#endif /* BOARD_F28379D_TI_SHIM_H */
