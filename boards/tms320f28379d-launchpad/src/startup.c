/* SPDX-License-Identifier: MIT */
/*
 * Flash entry point. With the boot pins at "boot to flash" the boot ROM branches to 0x080000
 * (section codestart, see f28379d_flash.cmd). The watchdog runs from reset with a 13 ms
 * timeout, shorter than the C run-time's start-up over the large .bss: disable it (WDCR at
 * 0x7029 = WDCHK 101b | WDDIS), then branch to the run-time's entry _c_int00, which calls main;
 * hal_board_init enables the watchdog again with its 0.84 s timeout.
 */
#if defined(__TI_COMPILER_VERSION__)
__asm("        .global code_start");
__asm("        .ref    _c_int00");
__asm("        .sect   \"codestart\"");
__asm("        .retain");
__asm("code_start:");
__asm("        SETC    OBJMODE");
__asm("        EALLOW");
__asm("        MOVZ    DP, #0x7029 >> 6");
__asm("        MOV     @0x7029, #0x0068");
__asm("        EDIS");
__asm("        LB      _c_int00");
__asm("        .text");
#else
typedef int board_startup_unused_t; /* gcc / clang check: nothing to compile here */
#endif
