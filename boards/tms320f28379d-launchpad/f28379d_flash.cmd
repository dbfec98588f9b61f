/* SPDX-License-Identifier: MIT */
/*
 * TMS320F28379D CPU1, boot from flash, EABI (cl2000 --abi=eabi). Written for this port.
 * Memory map: SPRUHM8 "Memory Map" (flash bank 0 sectors A..N at 0x080000, LSx/Dx/GSx RAM).
 *
 * The control interrupt and everything it calls run from RAM: .TI.ramfunc is loaded into flash
 * and copied to LS0..LS5 by hal_board_init (board_copy_ramfuncs, the linker symbols below)
 * before anything in it runs. The board marks its ISR and the flash set-up with
 * __attribute__((ramfunc)); the firmware's control-path objects are pulled in by name from the
 * servo_app / servo_core archives. UNVERIFIED: never linked here (no TI tools).
 */
--entry_point=code_start
--stack_size=0x400
--heap_size=0

MEMORY
{
    BEGIN       : origin = 0x080000, length = 0x000002   /* boot-to-flash entry */
    FLASH_A_L   : origin = 0x080002, length = 0x03BFFE   /* sectors A..L: code, constants */
    FLASH_M     : origin = 0x0BC000, length = 0x002000   /* parameter bank 0 (hal_nvm) */
    FLASH_N     : origin = 0x0BE000, length = 0x002000   /* parameter bank 1 (hal_nvm) */
    RAMM0       : origin = 0x000123, length = 0x0002DD
    RAMM1       : origin = 0x000400, length = 0x000400   /* stack */
    RAMD0_1     : origin = 0x00B000, length = 0x001000
    RAMLS0_5    : origin = 0x008000, length = 0x003000   /* .TI.ramfunc: ISR and the law */
    RAMGS0_15   : origin = 0x00C000, length = 0x010000   /* .bss: rings and state */
    RESET       : origin = 0x3FFFC0, length = 0x000002
}

SECTIONS
{
    codestart   : > BEGIN
    .text       : > FLASH_A_L
    .cinit      : > FLASH_A_L
    .const      : > FLASH_A_L
    .init_array : > FLASH_A_L
    .switch     : > FLASH_A_L
    .reset      : > RESET, TYPE = DSECT

    .stack      : > RAMM1
    .data       : > RAMD0_1
    .sysmem     : > RAMD0_1
    .bss        : >> RAMGS0_15

    .TI.ramfunc :
    {
        *(.TI.ramfunc)
        -l libservo_app.a<servo_isr.c.obj> (.text)
        -l libservo_app.a<servo_link.c.obj> (.text)
        -l libservo_app.a<servo_mode.c.obj> (.text)
        -l libservo_app.a<servo_fault.c.obj> (.text)
        -l libservo_app.a<move_profile.c.obj> (.text)
        -l libservo_app.a<trk_ref.c.obj> (.text)
        -l libservo_app.a<band_monitor.c.obj> (.text)
        -l libservo_app.a<dist_meter.c.obj> (.text)
        -l libservo_app.a<mailbox.c.obj> (.text)
        -l libservo_app.a<recorder.c.obj> (.text)
        -l libservo_app.a<excite.c.obj> (.text)
        -l libservo_core.a<smrc_arx.c.obj> (.text)
        -l libservo_core.a<smrc_pp.c.obj> (.text)
        -l libservo_core.a<smrc_period.c.obj> (.text)
        -l libservo_core.a<smrc.c.obj> (.text)
        -l libservo_core.a<reaching_law.c.obj> (.text)
        -l libservo_core.a<delay_line.c.obj> (.text)
        -l libservo_core.a<fmath.c.obj> (.text)
    }
    LOAD = FLASH_A_L, RUN = RAMLS0_5,
    LOAD_START(RamfuncsLoadStart), LOAD_END(RamfuncsLoadEnd), LOAD_SIZE(RamfuncsLoadSize),
    RUN_START(RamfuncsRunStart), RUN_END(RamfuncsRunEnd), RUN_SIZE(RamfuncsRunSize),
    ALIGN(8)

    /* the parameter sectors hold no program data: nothing is placed in FLASH_M / FLASH_N */
}
