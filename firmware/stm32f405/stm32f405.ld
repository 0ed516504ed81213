/* stm32f405.ld — STM32F405RG/VG memory map (RM0090 2.3): 1 MB flash at
 * 0x0800 0000, 128 KB SRAM (SRAM1 112 KB + SRAM2 16 KB) at 0x2000 0000,
 * 64 KB CCM at 0x1000 0000 (unused). The stack is its own section at the
 * bottom of SRAM (overflow faults, see below), so the map and
 * --print-memory-usage show it; static RAM is .data + .bss (+ this stack). */
ENTRY(Reset_Handler)

/* Sectors 10 and 11 (0x080C 0000 .. 0x080F FFFF, 2 x 128 KB) hold the
 * parameter store's copies A and B (hal/stm32f405/flash.c): the image
 * gets sectors 0..9 (768 KB) and the link fails if it would grow into them. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 768K
  STORE (r)   : ORIGIN = 0x080C0000, LENGTH = 256K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

_stack_size = 0x1000;  /* 4 KB thread stack (PSP): the step's worst case from -fstack-usage */
_hstack_size = 0x400;  /* 1 KB handler stack (MSP): interrupt and fault frames */

SECTIONS
{
  .isr_vector : ALIGN(4)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text : ALIGN(4)
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  /* The thread stack first, at the bottom of SRAM: an overflow runs into
   * the reserved hole below 0x2000 0000 and faults instead of corrupting
   * .data/.bss. main runs on it (PSP); exceptions run on their own stack
   * (MSP) right above it, so the fault handler still has a stack to turn
   * the motors off with when the thread stack is exhausted. */
  .stack (NOLOAD) : ALIGN(8)
  {
    _sstack = .;
    . = . + _stack_size;
    _estack = .;
  } > RAM

  .hstack (NOLOAD) : ALIGN(8)
  {
    _shstack = .;
    . = . + _hstack_size;
    _ehstack = .;
  } > RAM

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
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM

  /DISCARD/ : { *(.ARM.attributes) *(.comment) *(.note*) }
}
