/* SPDX-License-Identifier: MIT */
/* mps2-an386 as QEMU emulates it (hw/arm/mps2.c): 4 MB ZBT SSRAM1 at 0 (the vector table is read
 * at 0 on reset), 4 MB SSRAM2/3 at 0x20000000. Code and constants in SSRAM1, data, bss and the
 * stack in SSRAM2/3; .data is loaded after the code and copied by Reset_Handler. */
ENTRY(Reset_Handler)

MEMORY
{
    SSRAM1 (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    SSRAM23 (rw) : ORIGIN = 0x20000000, LENGTH = 4M
}

_estack = ORIGIN(SSRAM23) + LENGTH(SSRAM23);

SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > SSRAM1
    .text :
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > SSRAM1
    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > SSRAM1
    .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > SSRAM1
    . = ALIGN(4);
    _sidata = LOADADDR(.data);
    .data :
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > SSRAM23 AT > SSRAM1
    .bss (NOLOAD) :
    {
        _sbss = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > SSRAM23
    end = _ebss;
    _end = _ebss;
}
