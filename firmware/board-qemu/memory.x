/* QEMU mps2-an386 (AN386, same map as AN385; hw/arm/mps2.c):
   ZBT SSRAM1   0x0000_0000, 4 MiB: code (loaded by -kernel, vector table at 0)
   ZBT SSRAM2/3 0x2000_0000, 4 MiB: data and stack */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
