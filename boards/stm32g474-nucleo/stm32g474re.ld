/* SPDX-License-Identifier: MIT */
/*
 * STM32G474RE (RM0440 2.2 memory map): 512 kB flash at 0x08000000, the last 8 kB kept for the
 * parameter NVM (src/nvm.c: 0x0807E000 and 0x0807F000); SRAM1 (80 kB) + SRAM2 (16 kB) + the
 * CCM SRAM's alias at 0x20018000 (32 kB; RM0440 2.4: "mapped at 0x10000000 and end of SRAM2")
 * form one contiguous 128 kB RAM from 0x20000000.
 * Everything runs from flash (prefetch + ART caches on, 4 wait states): the default history
 * capacity (SERVO_N_MAX = 10000: an 80 kB ring) and the interrupt's state (17 kB) need 98.5 kB,
 * more than SRAM1 + SRAM2, so the CCM SRAM serves as data here, not as code (README).
 */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 504K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

STACK_SIZE = 6K;   /* main stack (MSP): background + the control interrupt + exception frames;
                      stack_depth.py bounds their nested need (3.7 kB) by it at each build */

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  _sidata = LOADADDR(.data);
  .data : ALIGN(4)
  {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) : ALIGN(4)
  {
    _sbss = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    . = . + STACK_SIZE;
  } > RAM
  _estack = ORIGIN(RAM) + LENGTH(RAM);
  ASSERT(ADDR(.stack) + SIZEOF(.stack) <= _estack, "RAM overflow: .bss + stack exceed 128 kB")

  /DISCARD/ : { *(.ARM.attributes) *(.comment) }
}
