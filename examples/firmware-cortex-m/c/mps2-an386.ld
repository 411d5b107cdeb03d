/* QEMU mps2-an386 (Cortex-M4F): code in SSRAM1 at 0x0, data in SSRAM2/3 at 0x20000000,
   limited to 128 KB as on a stimulator's MCU. The stack grows down from the top of RAM. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
ENTRY(reset_handler)
__stack_top = ORIGIN(RAM) + LENGTH(RAM);
/* The stack tendon needs (docs/firmware.md: init is the deepest call, 15 880 B measured),
   and a quarter more, reserved: the link fails if .data and .bss leave less. At run time nothing stops an
   overflow from writing into .bss (the simulator's storage); see docs/firmware.md. */
__stack_size = 20K;
SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH
  .text : { *(.text*) *(.rodata*) KEEP(*(.init)) KEEP(*(.fini)) } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  __etext = .;
  .data : AT(__etext) { __data_start__ = .; *(.data*) . = ALIGN(4); __data_end__ = .; } > RAM
  .bss (NOLOAD) : { __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(8); __bss_end__ = .; } > RAM
  end = .;
  __end__ = .;
}
ASSERT(__bss_end__ + __stack_size <= __stack_top, "RAM: less than __stack_size (20 KB) left for the stack")
