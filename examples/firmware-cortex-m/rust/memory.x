/* QEMU mps2-an386: SSRAM1 (4 MB) at 0x00000000 holds the code; SSRAM2/3 at 0x20000000
   the data. RAM is limited to 128 KB here, what a stimulator's MCU would have. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
