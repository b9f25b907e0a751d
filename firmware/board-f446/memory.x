/* STM32F446RE: 512 KiB flash, 128 KiB SRAM (SRAM1 112 KiB + SRAM2 16 KiB,
   contiguous). The QEMU smoke build (STM32F405) fits the same map. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
